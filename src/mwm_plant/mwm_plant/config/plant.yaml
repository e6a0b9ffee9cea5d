# Plant parameters of the emulated telehandler (thesis Table A.1 defaults).
# Loaded by plant_node (ROS 2 parameter file layout) and by the offline library alike.
# Units are in the key names; sources: [A.1] thesis Table A.1, [T5.1]/[T5.2] thesis Tables 5.1/5.2,
# [cat] Sauer-Danfoss catalogue values quoted in the thesis, [est] our estimate (see README).
plant_node:
  ros__parameters:
    sim:
      step_s: 0.001  # fixed integration step [s] [est]; range 0.0001..0.005
    engine:
      max_power_kw: 75.0  # maximum power at rated speed [A.1]; range 5..1000
      max_speed_rpm: 2400.0  # rated = maximum speed n_max [A.1]; range 1000..5000
      idle_speed_rpm: 850.0  # idle speed n_idl [A.1]; range 300..1500
      min_speed_rpm: 650.0  # minimum speed; below it the engine stalls [A.1]; range 200..1200
      peak_torque_speed_rpm: 1600.0  # speed of the torque peak [est]; range 800..3000
      torque_rise: 0.155  # T_peak/T_rated - 1; <= 0.166 keeps the power peak at rated speed [est]; range 0..0.6
      overspeed_rpm: 2800.0  # engine speed above which diagnostics report overspeed (rated + about 15 %) [est]; range 1000..8000
      inertia_kgm2: 1.0  # engine + pump rotating inertia J_CE [A.1]; range 0.05..20
      rack_time_constant_s: 0.1  # fuel rack delay t_fr, eq. 4.7 [A.1]; range 0.001..2
      brake_power_max_pct: 60.0  # shuffle (braking) power at max speed, % of P_max [A.1]; range 0..100
      brake_power_min_pct: 10.0  # shuffle power at min speed, % of P_max [A.1]; range 0..100
      friction_power_max_pct: 19.0  # friction power while firing at max speed, % of P_max (FMEP 1.6 bar) [est]; range 0..100
      friction_power_min_pct: 3.5  # friction power while firing at min speed, % of P_max (FMEP 1.1 bar) [est]; range 0..100
      bsfc_min_g_kwh: 210.0  # minimum specific fuel consumption [A.1]; range 150..400
      bsfc_best_speed_rpm: 1500.0  # speed of best indicated efficiency [est]; range 600..4000
      bsfc_speed_falloff: 0.5  # indicated efficiency fall-off: 1 - k((n-n_best)/n_max)^2 [est]; range 0..3
      fuel_lhv_mj_kg: 42.7  # diesel lower heating value (EN 590) [est]; range 30..50
      fuel_density_kg_l: 0.835  # diesel density (EN 590: 0.820-0.845) [est]; range 0.7..1
      governor_demand_low_rpm: 850.0  # allowed-speed-difference map point 1 (Fig. 4.4) [est]; range 300..5000
      governor_demand_mid_rpm: 1600.0  # map point 2 [est]; range 300..5000
      governor_demand_high_rpm: 2400.0  # map point 3 [est]; range 300..5000
      governor_allowed_low_rpm: 60.0  # allowed speed difference e_alw at point 1 [est]; range 5..600
      governor_allowed_mid_rpm: 90.0  # e_alw at point 2 [est]; range 5..600
      governor_allowed_high_rpm: 120.0  # e_alw at point 3 [est]; range 5..600
    hst:
      pump_displacement_cc: 78.0  # H1 pump maximum displacement [cat]; range 5..500
      motor_displacement_cc: 110.0  # S51 motor maximum displacement [cat]; range 5..500
      motor_min_ratio: 0.4  # motor minimum-displacement stop, fraction of max [est]; range 0.05..1
      pump_max_speed_rpm: 3400.0  # pump maximum speed, H1 078 class (data sheet 'maximum speed') [cat]; range 500..10000
      motor_max_speed_rpm: 5000.0  # motor maximum speed at reduced displacement, S51 110 class [est]; range 500..10000
      bulk_modulus_bar: 12000.0  # effective bulk modulus of oil + hoses [est]; range 1000..20000
      line_volume_l: 1.0  # oil volume of each loop line A, B [est]; range 0.05..20
      charge_pressure_bar: 25.0  # charge pressure [cat]; range 5..50
      charge_pump_cc: 17.0  # charge pump displacement [cat]; range 0..100
      charge_pump_efficiency: 0.8  # charge pump total efficiency [est]; range 0.1..1
      check_valve_conductance_lpm_bar: 50.0  # charge check valve conductance [est]; range 1..1000
      relief_pressure_bar: 420.0  # high-pressure relief setting, differential [cat]; range 100..500
      relief_conductance_lpm_bar: 30.0  # relief conductance above cracking [est]; range 0.5..200
      rated_pressure_bar: 300.0  # rating point pressure of the efficiencies below [est]; range 50..500
      rated_speed_rpm: 2000.0  # rating point speed of the efficiencies below [est]; range 500..5000
      pump_volumetric_efficiency: 0.97  # pump eta_v at the rating point (eq. 4.12) [est]; range 0.7..1
      pump_mh_efficiency: 0.95  # pump eta_mh at the rating point (eq. 4.11) [est]; range 0.7..1
      motor_volumetric_efficiency: 0.97  # motor eta_v at the rating point (eq. 4.16) [est]; range 0.7..1
      motor_mh_efficiency: 0.95  # motor eta_mh, thesis range 0.93-0.98 (eq. 3.8) [cat]; range 0.7..1
      internal_leak_share: 0.7  # share of the volumetric loss that is cross-port leakage [est]; range 0..1
      pressure_friction_share: 0.6  # share of the torque loss proportional to pressure [est]; range 0..1
      viscous_friction_share: 0.3  # share of the torque loss proportional to speed [est]; range 0..1
      friction_speed_scale_rad_s: 0.5  # smoothing of the friction sign near zero speed [est]; range 0.01..20
    actuators:
      edc_threshold_current_ma: 350.0  # EDC threshold current [T5.1]; range 0..2000
      edc_end_current_ma: 820.0  # EDC end current (full displacement) [T5.1]; range 0..2000
      edc_max_current_ma: 920.0  # EDC maximum current [T5.1]; range 0..2000
      edc_time_constant_s: 0.15  # swashplate servo time constant [est]; range 0.001..5
      edc_rate_limit_per_s: 2.0  # swashplate rate limit, full strokes per second [est]; range 0.05..100
      d8_start_current_ma: 320.0  # D8 start current (maximum displacement) [T5.2]; range 0..2000
      d8_end_current_ma: 594.0  # D8 end current (minimum displacement) [T5.2]; range 0..2000
      d8_max_current_ma: 750.0  # D8 maximum current [T5.2]; range 0..2000
      d8_time_constant_s: 0.2  # bent-axis servo time constant [est]; range 0.001..5
      d8_rate_limit_per_s: 1.5  # bent-axis rate limit [est]; range 0.05..100
      pcor_start_pressure_bar: 330.0  # PCOR start pressure, settable 110-370 bar [cat]; range 110..370
      pcor_band_bar: 15.0  # pressure rise over which PCOR drives the motor to max [est]; range 1..100
    gearbox:
      ratio_1: 3.5  # first gear ratio [A.1]; range 0.5..20
      ratio_2: 1.0  # second gear ratio [A.1]; range 0.2..20
      efficiency: 0.9  # gearbox efficiency, driving and braking [A.1]; range 0.5..1
      neutral_time_s: 0.2  # torque interruption before synchronising [est]; range 0..5
      synchroniser_torque_nm: 400.0  # synchroniser friction torque at the input [est]; range 1..5000
      input_inertia_kgm2: 0.05  # motor + gearbox input inertia [est]; range 0.001..5
    differential:
      final_ratio: 20.0  # central differential (final) ratio [A.1]; range 1..100
      efficiency: 0.9  # differential efficiency [A.1]; range 0.5..1
      front_torque_share: 0.5  # front share of the torque, open mode [A.1]; range 0.05..0.95
      lock_speed_tolerance_rad_s: 0.5  # axle speed difference below which the lock engages [est]; range 0.001..50
    wheels:
      radius_m: 0.5  # wheel radius r_w [A.1]; range 0.1..2
      inertia_kgm2: 100.0  # wheel/axle moment of inertia, per axle [A.1]; range 1..2000
      relaxation_length_m: 0.3  # longitudinal relaxation length of the tyre [est]; range 0.02..3
      deflection_damping_ratio: 0.7  # damping of the tyre deflection, fraction of critical [est]; range 0..3
      max_brake_torque_nm: 20000.0  # largest accepted service brake torque per axle [est]; range 100..200000
      park_brake_torque_nm: 20000.0  # park brake (spring-applied, hydraulically released) holding torque per axle; holds the maximum mass on the maximum slope on one axle alone (README) [est]; range 0..200000
      park_brake_engage_time_s: 0.5  # park brake: time from release pressure off to the full holding torque [est]; range 0.01..10
      park_brake_release_time_s: 0.3  # park brake: time from release pressure on to zero torque [est]; range 0.01..10
    body:
      mass_kg: 7000.0  # vehicle mass m_CoG [A.1]; range 500..100000
      cog_to_front_axle_m: 1.5  # l_F [A.1]; range 0.1..10
      cog_to_rear_axle_m: 1.5  # l_R [A.1]; range 0.1..10
      cog_height_m: 0.7  # h_CoG [A.1]; range 0.1..5
      drag_coefficient: 0.9  # C_X [A.1]; range 0..3
      frontal_area_m2: 5.0  # S_X [A.1]; range 0..50
      air_density_kg_m3: 1.2  # rho_A [est]; range 0.5..1.5
      gravity_m_s2: 9.81  # g [thesis]; range 9.7..9.9
      payload_ahead_of_front_axle_m: 1.0  # payload CoG ahead of the front axle (forks) [est]; range -10..10
      payload_height_m: 1.0  # payload CoG height [est]; range 0..10
      max_payload_kg: 2500.0  # largest accepted payload: rated load of the thesis' GTH-5519 class (5,500 lb) [cat]; range 0..100000
      max_slope_rad: 0.4  # largest accepted |slope| (42 %, a telehandler's gradeability class) [est]; range 0..0.6
