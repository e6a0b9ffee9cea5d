# Measured state of the emulated telehandler (plant output), published by plant_node.
# Units: SI throughout (REP 103), the unit of each field in brackets after it.
# Signs: forward travel is positive; a positive torque drives the vehicle forward.
# The thesis' signal tables 4.1-4.8 and 5.3 map onto these fields (README "Signals").

std_msgs/Header header
float64 sim_time                    # [s] machine time since the last reset

# --- Diesel engine (Table 4.1) ---
float64 engine_speed                # [rad/s] crankshaft speed n_CE
float64 engine_speed_demand         # [rad/s] governor set point n_DE
float64 engine_torque               # [N m] indicated (net shaft) torque T_ID; negative when motored
float64 engine_load_torque          # [N m] pump torque on the crankshaft T_CE
float64 engine_power                # [W] shaft power P_CE
float64 fuel_rack                   # [1] relative fuel rack position fr_CE, 0..1
float64 fuel_rate                   # [m^3/s] volumetric fuel flow (1 l/h = 2.7778e-7 m^3/s)
float64 fuel_used                   # [m^3] fuel used since reset (1 l = 1e-3 m^3)
float64 specific_fuel_consumption   # [kg/J] g_CE at the operating point (210 g/kWh = 5.833e-8 kg/J)
bool engine_stalled                 # engine speed fell below the minimum speed; engine stopped

# --- Hydrostatic transmission (Table 4.2) ---
float64 pump_displacement_ratio     # [1] zeta_P, -1..1 (negative = reverse)
float64 motor_displacement_ratio    # [1] zeta_M, 0..1 of the maximum motor displacement
float64 pump_displacement           # [m^3/rad] signed pump displacement (78 cc/rev = 1.2414e-5 m^3/rad)
float64 motor_displacement          # [m^3/rad] motor displacement (110 cc/rev = 1.7507e-5 m^3/rad)
float64 pressure_a                  # [Pa] line A pressure (high side when driving forward)
float64 pressure_b                  # [Pa] line B pressure
float64 pump_flow                   # [m^3/s] effective pump flow into line A (negative = into line B)
float64 motor_speed                 # [rad/s] motor shaft speed n_HM
float64 motor_torque                # [N m] motor shaft torque T_HM
float64 pump_torque                 # [N m] pump shaft torque T^P (load torque on the engine)
bool relief_valve_open              # a high-pressure relief valve is passing flow
bool pressure_override_active       # the motor's pressure compensator override (PCOR) is acting

# --- Gearbox and central differential (Tables 4.3, 4.4) ---
uint8 gear                          # engaged gear 1 or 2; 0 while shifting (torque interrupted)
uint8 gear_target                   # gear being shifted into (equals gear when not shifting)
bool diff_locked                    # central differential lock engaged
float64 gearbox_output_speed        # [rad/s] n_GB
float64 gearbox_output_torque       # [N m] T_GB

# --- Axles / wheels (Table 4.7), front and rear ---
float64 front_axle_speed            # [rad/s] n_TF
float64 rear_axle_speed             # [rad/s] n_TR
float64 front_axle_torque           # [N m] drive torque into the front axle T_TF
float64 rear_axle_torque            # [N m] drive torque into the rear axle T_TR
float64 front_slip                  # [1] longitudinal slip s_LF (transient, relaxation-length model)
float64 rear_slip                   # [1] longitudinal slip s_LR
float64 front_tractive_force        # [N] F_LF
float64 rear_tractive_force         # [N] F_LR
float64 front_normal_force          # [N] F_ZF
float64 rear_normal_force           # [N] F_ZR
float64 front_brake_torque          # [N m] applied service brake torque T_BF
float64 rear_brake_torque           # [N m] applied service brake torque T_BR
bool park_brake_applied             # park brake commanded on (release pressure off) or still holding torque
float64 park_brake_torque           # [N m] park brake torque per axle now (0 released .. wheels.park_brake_torque_nm)

# --- Vehicle body (Table 4.8) ---
float64 position                    # [m] signed position along the path x_0
float64 distance                    # [m] path length travelled (always increasing)
float64 velocity                    # [m/s] v_CoG
float64 acceleration                # [m/s^2] dv_CoG/dt
float64 slope                       # [rad] road slope theta (positive = uphill in forward direction)
float64 total_mass                  # [kg] vehicle mass plus payload
float64 payload_mass                # [kg]
float64 loading_force               # [N] loading (digging) resistance acting against travel
float64 drag_force                  # [N] F_AR

# --- Energy bookkeeping ---
EnergyBalance energy

string active_faults                # faults active in the plant at this state, 'TARGET.MODE[=VALUE]' joined by ';'
                                    # in catalogue order ('' = none); mwm_common.faults, README 'Fault injection'
