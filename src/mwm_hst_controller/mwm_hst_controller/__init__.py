"""mwm_hst_controller: a package of mwm-hil, the hardware-in-the-loop telehandler emulator."""
