"""mwm_bringup: a package of mwm-hil, the hardware-in-the-loop telehandler emulator."""
