"""mwm_desk: the live control desk of the mwm-hil emulator (a web page served by desk_node)."""
