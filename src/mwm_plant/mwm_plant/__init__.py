"""mwm_plant: a package of mwm-hil, the hardware-in-the-loop telehandler emulator."""
