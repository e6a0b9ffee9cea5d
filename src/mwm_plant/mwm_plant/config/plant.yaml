# Plant parameters of the emulated telehandler (thesis Table A.1 defaults).
# Loaded by plant_node (ROS 2 parameter file layout) and by the offline library alike.
# Units are in the key names; sources: [A.1] thesis Table A.1, [T5.1]/[T5.2] thesis
# Tables 5.1/5.2, [cat] Sauer-Danfoss catalogue values quoted in the thesis, [est] our
# estimate (see the README). Generated from mwm_plant.physics.params.SCHEMA: do not edit,
# run python ros2_ws/gen_docs.py --write.
plant_node:
  ros__parameters:
    # --- simulation
    sim:
      step_s: 0.001  # fixed integration step [s]; a number in [0.0001, 0.005] [est]; read-only at run time
    # --- diesel engine (thesis 4.3, Table A.1, mask Fig. 4.7)
    engine:
      max_power_kw: 75.0  # maximum power at rated speed [kW]; a number in [5, 1000] [A.1]
      max_speed_rpm: 2400.0  # rated = maximum speed n_max [rpm]; a number in [1000, 5000] [A.1]
      idle_speed_rpm: 850.0  # idle speed n_idl [rpm]; a number in [300, 1500] [A.1]
      min_speed_rpm: 650.0  # minimum speed; below it the engine stalls [rpm]; a number in [200, 1200] [A.1]
      peak_torque_speed_rpm: 1600.0  # speed of the torque peak [rpm]; a number in [800, 3000] [est]
      torque_rise: 0.155  # T_peak/T_rated - 1; <= 0.166 keeps the power peak at rated speed; a number in [0, 0.6] [est]
      overspeed_rpm: 2800.0  # engine speed above which diagnostics report overspeed (rated + about 15 %) [rpm]; a number in [1000, 8000] [est]
      inertia_kgm2: 1.0  # engine + pump rotating inertia J_CE [kg m^2]; a number in [0.05, 20] [A.1]
      rack_time_constant_s: 0.1  # fuel rack delay t_fr, eq. 4.7 [s]; a number in [0.001, 2] [A.1]
      brake_power_max_pct: 60.0  # shuffle (braking) power at max speed, % of P_max [%]; a number in [0, 100] [A.1]
      brake_power_min_pct: 10.0  # shuffle power at min speed, % of P_max [%]; a number in [0, 100] [A.1]
      friction_power_max_pct: 19.0  # friction power while firing at max speed, % of P_max (FMEP 1.6 bar) [%]; a number in [0, 100] [est]
      friction_power_min_pct: 3.5  # friction power while firing at min speed, % of P_max (FMEP 1.1 bar) [%]; a number in [0, 100] [est]
      bsfc_min_g_kwh: 210.0  # minimum specific fuel consumption [g/kWh]; a number in [150, 400] [A.1]
      bsfc_best_speed_rpm: 1500.0  # speed of best indicated efficiency [rpm]; a number in [600, 4000] [est]
      bsfc_speed_falloff: 0.5  # indicated efficiency fall-off: 1 - k((n-n_best)/n_max)^2; a number in [0, 3] [est]
      fuel_lhv_mj_kg: 42.7  # diesel lower heating value (EN 590) [MJ/kg]; a number in [30, 50] [est]
      fuel_density_kg_l: 0.835  # diesel density (EN 590: 0.820-0.845) [kg/l]; a number in [0.7, 1] [est]
      governor_demand_low_rpm: 850.0  # allowed-speed-difference map point 1 (Fig. 4.4) [rpm]; a number in [300, 5000] [est]
      governor_demand_mid_rpm: 1600.0  # map point 2 [rpm]; a number in [300, 5000] [est]
      governor_demand_high_rpm: 2400.0  # map point 3 [rpm]; a number in [300, 5000] [est]
      governor_allowed_low_rpm: 60.0  # allowed speed difference e_alw at point 1 [rpm]; a number in [5, 600] [est]
      governor_allowed_mid_rpm: 90.0  # e_alw at point 2 [rpm]; a number in [5, 600] [est]
      governor_allowed_high_rpm: 120.0  # e_alw at point 3 [rpm]; a number in [5, 600] [est]
    # --- hydrostatic transmission (thesis 4.4)
    hst:
      pump_displacement_cc: 78.0  # H1 pump maximum displacement [cm^3/rev]; a number in [5, 500] [cat]
      motor_displacement_cc: 110.0  # S51 motor maximum displacement [cm^3/rev]; a number in [5, 500] [cat]
      motor_min_ratio: 0.4  # motor minimum-displacement stop, fraction of max; a number in [0.05, 1] [est]
      pump_max_speed_rpm: 3400.0  # pump maximum speed, H1 078 class (data sheet figure as recalled, not checked) [rpm]; a number in [500, 10000] [est]
      motor_max_speed_rpm: 5000.0  # motor maximum speed at reduced displacement, S51 110 class [rpm]; a number in [500, 10000] [est]
      bulk_modulus_bar: 12000.0  # effective bulk modulus of oil + hoses [bar]; a number in [1000, 20000] [est]
      line_volume_l: 1.0  # oil volume of each loop line A, B [l]; a number in [0.05, 20] [est]
      charge_pressure_bar: 25.0  # charge pressure [bar]; a number in [5, 50] [cat]
      charge_pump_cc: 17.0  # charge pump displacement [cm^3/rev]; a number in [0, 100] [cat]
      charge_pump_efficiency: 0.8  # charge pump total efficiency; a number in [0.1, 1] [est]
      check_valve_conductance_lpm_bar: 50.0  # charge check valve conductance [(l/min)/bar]; a number in [1, 1000] [est]
      relief_pressure_bar: 420.0  # high-pressure relief setting, differential [bar]; a number in [100, 500] [cat]
      relief_conductance_lpm_bar: 30.0  # relief conductance above cracking [(l/min)/bar]; a number in [0.5, 200] [est]
      rated_pressure_bar: 300.0  # rating point pressure of the efficiencies below [bar]; a number in [50, 500] [est]
      rated_speed_rpm: 2000.0  # rating point speed of the efficiencies below [rpm]; a number in [500, 5000] [est]
      pump_volumetric_efficiency: 0.97  # pump eta_v at the rating point (eq. 4.12); a number in [0.7, 1] [est]
      pump_mh_efficiency: 0.95  # pump eta_mh at the rating point (eq. 4.11); a number in [0.7, 1] [est]
      motor_volumetric_efficiency: 0.97  # motor eta_v at the rating point (eq. 4.16); a number in [0.7, 1] [est]
      motor_mh_efficiency: 0.95  # motor eta_mh, thesis range 0.93-0.98 (eq. 3.8); a number in [0.7, 1] [cat]
      internal_leak_share: 0.7  # share of the volumetric loss that is cross-port leakage; a number in [0, 1] [est]
      pressure_friction_share: 0.6  # share of the torque loss proportional to pressure; a number in [0, 1] [est]
      viscous_friction_share: 0.3  # share of the torque loss proportional to speed; a number in [0, 1] [est]
      friction_speed_scale_rad_s: 0.5  # smoothing of the friction sign near zero speed [rad/s]; a number in [0.01, 20] [est]
    # --- displacement actuators (thesis 5.4, 5.5)
    actuators:
      edc_threshold_current_ma: 350.0  # EDC threshold current [mA]; a number in [0, 2000] [T5.1]
      edc_end_current_ma: 820.0  # EDC end current (full displacement) [mA]; a number in [0, 2000] [T5.1]
      edc_max_current_ma: 920.0  # EDC maximum current [mA]; a number in [0, 2000] [T5.1]
      edc_time_constant_s: 0.15  # swashplate servo time constant [s]; a number in [0.001, 5] [est]
      edc_rate_limit_per_s: 2.0  # swashplate rate limit, full strokes per second [1/s]; a number in [0.05, 100] [est]
      d8_start_current_ma: 320.0  # D8 start current (maximum displacement) [mA]; a number in [0, 2000] [T5.2]
      d8_end_current_ma: 594.0  # D8 end current (minimum displacement) [mA]; a number in [0, 2000] [T5.2]
      d8_max_current_ma: 750.0  # D8 maximum current [mA]; a number in [0, 2000] [T5.2]
      d8_time_constant_s: 0.2  # bent-axis servo time constant [s]; a number in [0.001, 5] [est]
      d8_rate_limit_per_s: 1.5  # bent-axis rate limit [1/s]; a number in [0.05, 100] [est]
      pcor_start_pressure_bar: 330.0  # PCOR start pressure, settable 110-370 bar [bar]; a number in [110, 370] [cat]
      pcor_band_bar: 15.0  # pressure rise over which PCOR drives the motor to max [bar]; a number in [1, 100] [est]
    # --- gearbox (thesis 4.5)
    gearbox:
      ratio_1: 3.5  # first gear ratio; a number in [0.5, 20] [A.1]
      ratio_2: 1.0  # second gear ratio; a number in [0.2, 20] [A.1]
      efficiency: 0.9  # gearbox efficiency, driving and braking; a number in [0.5, 1] [A.1]
      neutral_time_s: 0.2  # torque interruption before synchronising [s]; a number in [0, 5] [est]
      synchroniser_torque_nm: 400.0  # synchroniser friction torque at the input [N m]; a number in [1, 5000] [est]
      input_inertia_kgm2: 0.05  # motor + gearbox input inertia [kg m^2]; a number in [0.001, 5] [est]
    # --- central differential (thesis 4.6)
    differential:
      final_ratio: 20.0  # central differential (final) ratio; a number in [1, 100] [A.1]
      efficiency: 0.9  # differential efficiency; a number in [0.5, 1] [A.1]
      front_torque_share: 0.5  # front share of the torque, open mode; a number in [0.05, 0.95] [A.1]
      lock_speed_tolerance_rad_s: 0.5  # axle speed difference below which the lock engages [rad/s]; a number in [0.001, 50] [est]
    # --- wheels / axles (thesis 4.7), one equivalent wheel per axle
    wheels:
      radius_m: 0.5  # wheel radius r_w [m]; a number in [0.1, 2] [A.1]
      inertia_kgm2: 100.0  # wheel/axle moment of inertia, per axle [kg m^2]; a number in [1, 2000] [A.1]
      relaxation_length_m: 0.3  # longitudinal relaxation length of the tyre [m]; a number in [0.02, 3] [est]
      deflection_damping_ratio: 0.7  # damping of the tyre deflection, fraction of critical; a number in [0, 3] [est]
      max_brake_torque_nm: 20000.0  # largest accepted service brake torque per axle [N m]; a number in [100, 200000] [est]
      park_brake_torque_nm: 20000.0  # park brake (spring-applied, hydraulically released) holding torque per axle; holds the maximum mass on the maximum slope on one axle alone (README) [N m]; a number in [0, 200000] [est]
      park_brake_engage_time_s: 0.5  # park brake: time from release pressure off to the full holding torque [s]; a number in [0.01, 10] [est]
      park_brake_release_time_s: 0.3  # park brake: time from release pressure on to zero torque [s]; a number in [0.01, 10] [est]
    # --- vehicle body (thesis 4.8)
    body:
      mass_kg: 7000.0  # vehicle mass m_CoG [kg]; a number in [500, 100000] [A.1]
      cog_to_front_axle_m: 1.5  # l_F [m]; a number in [0.1, 10] [A.1]
      cog_to_rear_axle_m: 1.5  # l_R [m]; a number in [0.1, 10] [A.1]
      cog_height_m: 0.7  # h_CoG [m]; a number in [0.1, 5] [A.1]
      drag_coefficient: 0.9  # C_X; a number in [0, 3] [A.1]
      frontal_area_m2: 5.0  # S_X [m^2]; a number in [0, 50] [A.1]
      air_density_kg_m3: 1.2  # rho_A [kg/m^3]; a number in [0.5, 1.5] [est]
      gravity_m_s2: 9.81  # g [m/s^2]; a number in [9.7, 9.9] [thesis]
      payload_ahead_of_front_axle_m: 1.0  # payload CoG ahead of the front axle (forks) [m]; a number in [-10, 10] [est]
      payload_height_m: 1.0  # payload CoG height [m]; a number in [0, 10] [est]
      max_payload_kg: 2500.0  # largest accepted payload: rated load of the thesis' GTH-5519 (5,500 lb, its name) [kg]; a number in [0, 100000] [est]
      max_slope_rad: 0.4  # largest accepted |slope| (42 %, a telehandler's gradeability class) [rad]; a number in [0, 0.6] [est]
