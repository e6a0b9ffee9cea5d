# Energy bookkeeping of the plant since the last reset, all in [J].
# Sources and sinks balance: fuel_energy = engine_losses + engine_work (shaft),
# and the shaft work splits into the HST, gearbox, differential, tyre, rolling,
# drag, brake, loading-force losses plus the change in stored energy.
# balance_error = sum(inputs) - sum(losses) - stored; it is ~0 by construction
# of the integrator and is published so that a user can check it.

float64 fuel_energy             # [J] chemical energy of the burnt fuel (lower heating value)
float64 engine_work             # [J] net crankshaft work delivered to the pump shaft (negative when the HST drives the engine)
float64 engine_friction_loss    # [J] shuffle/friction work absorbed inside the engine when motored
float64 pump_loss               # [J] pump mechanical + volumetric losses
float64 motor_loss              # [J] motor mechanical + volumetric losses
float64 line_loss               # [J] relief, charge/check-valve and leakage throttling losses in the loop
float64 gearbox_loss            # [J] gearbox tooth losses and synchroniser slip during shifts
float64 differential_loss       # [J] central differential losses
float64 tyre_slip_loss          # [J] work of the tractive forces in the contact patch slip
float64 rolling_loss            # [J] rolling-resistance work
float64 drag_loss               # [J] aerodynamic drag work
float64 brake_loss              # [J] service brake work
float64 loading_work            # [J] work done against the loading (digging) force
float64 kinetic_energy          # [J] current kinetic energy (body + rotating parts)
float64 potential_energy        # [J] current potential energy relative to the start height
float64 hydraulic_energy        # [J] energy stored in the compressed oil of the loop lines
float64 balance_error           # [J] residual of the balance (engine_work - losses - stored energy change)
