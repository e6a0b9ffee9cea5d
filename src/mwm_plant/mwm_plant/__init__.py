"""mwm_plant: part of mwm-hil, the hardware-in-the-loop emulator of a hydrostatic telehandler."""
