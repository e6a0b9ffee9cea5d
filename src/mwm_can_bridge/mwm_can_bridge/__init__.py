"""mwm_can_bridge: a package of mwm-hil, the hardware-in-the-loop telehandler emulator."""
