"""mwm_cycles: working cycles of mwm-hil (scenarios, operator model, mwm-sim, driver node)."""
