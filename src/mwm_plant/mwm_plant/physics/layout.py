"""Index layout of the flat arrays the compiled step function works on.

The physics runs on four float64 vectors so that one machine and a batch of machines share
one compiled kernel: ``x`` (state), ``u`` (inputs), ``p`` (parameters, SI) and ``y``
(auxiliary outputs of the last step). Module-level integers are frozen by numba at compile
time, so indexing costs nothing. The parameter slots are those of the parameter schema
(``params.SCHEMA``), named here where the kernel reads them.
"""

from __future__ import annotations

from itertools import count

from .params import SCHEMA

# ---------------------------------------------------------------- state x
X_WE = 0  # engine speed [rad/s]
X_RACK = 1  # fuel rack position [1]
X_STALLED = 2  # 1.0 when the engine has stalled
X_ZP = 3  # pump displacement ratio [-1..1]
X_ZM = 4  # motor displacement ratio [min..1]
X_PA = 5  # line A pressure [Pa]
X_PB = 6  # line B pressure [Pa]
X_WM = 7  # motor shaft speed [rad/s]
X_WF = 8  # front axle speed [rad/s]
X_WR = 9  # rear axle speed [rad/s]
X_UF = 10  # front tyre longitudinal deflection [m]
X_UR = 11  # rear tyre longitudinal deflection [m]
X_V = 12  # vehicle speed [m/s]
X_POS = 13  # position along the path [m]
X_DIST = 14  # path length travelled [m]
X_GEAR = 15  # engaged gear (1, 2) or 0 while shifting
X_GEAR_TGT = 16  # gear being shifted into
X_SHIFT_T = 17  # time spent in the current shift [s]
X_DIFF = 18  # 1.0 when the central differential is locked
X_ACC = 19  # vehicle acceleration of the last step [m/s^2]
X_TIME = 20  # machine time [s]
X_PAYLOAD = 21  # payload mass being carried [kg]
X_FUEL = 22  # fuel used [m^3]
# energy accumulators [J]
X_E_FUEL = 23
X_E_ENG = 24  # net crankshaft work int(T_ID w) dt
X_E_ENGFR = 25  # engine friction / shuffle work
X_E_PUMP = 26
X_E_MOTOR = 27
X_E_LINE = 28
X_E_GB = 29
X_E_DIFF = 30
X_E_SLIP = 31
X_E_ROLL = 32
X_E_DRAG = 33
X_E_BRAKE = 34
X_E_LOAD = 35
X_E_POT = 36  # work against gravity int(m g sin(theta) v) dt
X_E_KE0 = 37  # kinetic + hydraulic energy at reset (reference for the balance)
X_STALL_COUNT = 38
X_RELIEF_T = 39  # time the relief valves were open [s]
X_PARK_T = 40  # park brake torque per axle now [N m] (spring force minus release pressure)
NX = 41

# ---------------------------------------------------------------- inputs u
U_IA = 0  # EDC solenoid A current [A]
U_IB = 1  # EDC solenoid B current [A]
U_IM = 2  # D8 solenoid current [A]
U_WREQ = 3  # engine speed request [rad/s]
U_GEAR_REQ = 4  # 0 keep, 1, 2
U_TBF = 5  # front service brake torque [N m]
U_TBR = 6  # rear service brake torque [N m]
U_DIFF_REQ = 7  # 1.0 = lock requested
U_SLOPE = 8  # road slope [rad]
U_FR = 9  # rolling resistance coefficient [1]
U_C1 = 10  # Burckhardt c1
U_C2 = 11  # Burckhardt c2
U_C3 = 12  # Burckhardt c3
U_FLOAD = 13  # loading (digging) force [N]
U_PAYLOAD = 14  # payload mass [kg]
U_PARK_REL = 15  # 1.0 = park brake release pressure on (released); 0.0 = spring-applied
NU = 16

# ---------------------------------------------------------------- parameters p (SI)
# Every schema parameter has a slot, in schema order (params.SCHEMA): its value in SI units
# (packing.pack). The names below are the slots the kernel reads; the derived coefficients
# packing.pack computes follow after the schema's slots.
P_INDEX: dict[str, int] = {q.key: i for i, q in enumerate(SCHEMA)}
_derived = count(len(P_INDEX))


def _slot(key: str) -> int:
    return P_INDEX[key]


P_DT = _slot("sim.step_s")  # integration step [s]
# engine
P_E_PMAX = _slot("engine.max_power_kw")  # [W]
P_E_WMAX = _slot("engine.max_speed_rpm")  # rated (maximum) speed [rad/s]
P_E_WIDL = _slot("engine.idle_speed_rpm")  # idle speed [rad/s]
P_E_WMIN = _slot("engine.min_speed_rpm")  # minimum (stall) speed [rad/s]
P_E_WPEAK = _slot("engine.peak_torque_speed_rpm")  # speed of peak torque [rad/s]
P_E_TRISE = _slot("engine.torque_rise")  # torque rise (T_peak / T_rated - 1) [1]
P_E_J = _slot("engine.inertia_kgm2")  # engine + pump inertia [kg m^2]
P_E_TFR = _slot("engine.rack_time_constant_s")  # fuel rack time constant (eq. 4.7) [s]
P_E_BRMAX = _slot("engine.brake_power_max_pct")  # shuffle power at rated speed / P_max [1]
P_E_BRMIN = _slot("engine.brake_power_min_pct")  # shuffle power at minimum speed / P_max [1]
P_E_FRMAX = _slot("engine.friction_power_max_pct")  # firing friction at rated speed / P_max
P_E_FRMIN = _slot("engine.friction_power_min_pct")  # firing friction at minimum speed / P_max
P_E_WBEST = _slot("engine.bsfc_best_speed_rpm")  # speed of best efficiency [rad/s]
P_E_ETAK = _slot("engine.bsfc_speed_falloff")  # efficiency fall-off with speed [1]
P_E_LHV = _slot("engine.fuel_lhv_mj_kg")  # fuel lower heating value [J/kg]
P_E_RHO = _slot("engine.fuel_density_kg_l")  # fuel density [kg/m^3]
# allowed speed difference map: demand speeds (3 points) [rad/s], allowed difference there
P_E_GOV_W0 = _slot("engine.governor_demand_low_rpm")  # [rad/s]
P_E_GOV_W1 = _slot("engine.governor_demand_mid_rpm")  # [rad/s]
P_E_GOV_W2 = _slot("engine.governor_demand_high_rpm")  # [rad/s]
P_E_GOV_E0 = _slot("engine.governor_allowed_low_rpm")  # [rad/s]
P_E_GOV_E1 = _slot("engine.governor_allowed_mid_rpm")  # [rad/s]
P_E_GOV_E2 = _slot("engine.governor_allowed_high_rpm")  # [rad/s]
# HST
P_H_DP = _slot("hst.pump_displacement_cc")  # pump displacement [m^3/rad]
P_H_DM = _slot("hst.motor_displacement_cc")  # motor displacement [m^3/rad]
P_H_ZMMIN = _slot("hst.motor_min_ratio")  # motor minimum displacement ratio (mechanical stop)
P_H_BETA = _slot("hst.bulk_modulus_bar")  # effective bulk modulus [Pa]
P_H_VLINE = _slot("hst.line_volume_l")  # volume of each line [m^3]
P_H_PCH = _slot("hst.charge_pressure_bar")  # charge pressure [Pa]
P_H_DCH = _slot("hst.charge_pump_cc")  # charge pump displacement [m^3/rad]
P_H_ETACH = _slot("hst.charge_pump_efficiency")  # charge pump total efficiency [1]
P_H_KCV = _slot("hst.check_valve_conductance_lpm_bar")  # check valve conductance [m^3/(s Pa)]
P_H_PREL = _slot("hst.relief_pressure_bar")  # high pressure relief setting (differential) [Pa]
P_H_KREL = _slot("hst.relief_conductance_lpm_bar")  # relief conductance [m^3/(s Pa)]
P_H_WEPS = _slot("hst.friction_speed_scale_rad_s")  # friction sign smoothing [rad/s]
# displacement actuators
P_A_EDC_I0 = _slot("actuators.edc_threshold_current_ma")  # EDC threshold current [A]
P_A_EDC_I1 = _slot("actuators.edc_end_current_ma")  # EDC end current [A]
P_A_EDC_IMAX = _slot("actuators.edc_max_current_ma")  # EDC maximum current [A]
P_A_EDC_TAU = _slot("actuators.edc_time_constant_s")  # pump servo time constant [s]
P_A_EDC_RATE = _slot("actuators.edc_rate_limit_per_s")  # pump servo rate limit [1/s]
P_A_D8_I0 = _slot("actuators.d8_start_current_ma")  # D8 start current (maximum displacement)
P_A_D8_I1 = _slot("actuators.d8_end_current_ma")  # D8 end current (minimum displacement) [A]
P_A_D8_IMAX = _slot("actuators.d8_max_current_ma")  # D8 maximum current [A]
P_A_D8_TAU = _slot("actuators.d8_time_constant_s")  # motor servo time constant [s]
P_A_D8_RATE = _slot("actuators.d8_rate_limit_per_s")  # motor servo rate limit [1/s]
P_A_PCOR = _slot("actuators.pcor_start_pressure_bar")  # PCOR start pressure [Pa]
P_A_PCOR_BAND = _slot("actuators.pcor_band_bar")  # PCOR regulation band [Pa]
# gearbox / differential
P_G_I1 = _slot("gearbox.ratio_1")  # first gear ratio [1]
P_G_I2 = _slot("gearbox.ratio_2")  # second gear ratio [1]
P_G_ETA = _slot("gearbox.efficiency")  # [1]
P_G_TNEUT = _slot("gearbox.neutral_time_s")  # neutral (torque interruption) phase [s]
P_G_TSYNC = _slot("gearbox.synchroniser_torque_nm")  # synchroniser torque at the input [N m]
P_G_JIN = _slot("gearbox.input_inertia_kgm2")  # motor + gearbox input inertia [kg m^2]
P_D_IF = _slot("differential.final_ratio")  # final (central differential) ratio
P_D_ETA = _slot("differential.efficiency")  # [1]
P_D_SHARE = _slot("differential.front_torque_share")  # front torque share, open differential
P_D_LOCKTOL = _slot("differential.lock_speed_tolerance_rad_s")  # lock engages below [rad/s]
# wheels
P_W_R = _slot("wheels.radius_m")  # wheel radius [m]
P_W_J = _slot("wheels.inertia_kgm2")  # per axle [kg m^2]
P_W_SIGMA = _slot("wheels.relaxation_length_m")  # relaxation length [m]
P_W_DAMP = _slot("wheels.deflection_damping_ratio")  # tyre deflection damping ratio [1]
P_W_TBMAX = _slot("wheels.max_brake_torque_nm")  # maximum service brake torque per axle [N m]
# park brake (spring-applied, hydraulically released; SAHR), acting at each axle
P_PB_TMAX = _slot("wheels.park_brake_torque_nm")  # holding torque per axle [N m]
# body
P_B_M = _slot("body.mass_kg")  # vehicle mass [kg]
P_B_LF = _slot("body.cog_to_front_axle_m")  # l_F [m]
P_B_LR = _slot("body.cog_to_rear_axle_m")  # l_R [m]
P_B_H = _slot("body.cog_height_m")  # h_CoG [m]
P_B_CX = _slot("body.drag_coefficient")  # C_X [1]
P_B_S = _slot("body.frontal_area_m2")  # S_X [m^2]
P_B_RHO = _slot("body.air_density_kg_m3")  # rho_A [kg/m^3]
P_B_G = _slot("body.gravity_m_s2")  # g [m/s^2]
P_B_PX = _slot("body.payload_ahead_of_front_axle_m")  # payload ahead of the front axle [m]
P_B_PH = _slot("body.payload_height_m")  # payload height [m]
# environment envelope (limits.check_environment; not used by the kernel)
P_LIM_PAYLOAD = _slot("body.max_payload_kg")  # maximum payload [kg]
P_LIM_SLOPE = _slot("body.max_slope_rad")  # maximum |slope| [rad]
# derived by packing.pack
P_E_ETA0 = next(_derived)  # indicated efficiency at the best speed (from the BSFC minimum)
P_H_KLP = next(_derived)  # pump internal (cross-port) leakage [m^3/(s Pa)]
P_H_KEP = next(_derived)  # pump external (case) leakage per line [m^3/(s Pa)]
P_H_KLM = next(_derived)  # motor internal leakage [m^3/(s Pa)]
P_H_KEM = next(_derived)  # motor external leakage per line [m^3/(s Pa)]
P_H_CFP = next(_derived)  # pump pressure-proportional friction [1] (T = c D_max |dp|)
P_H_CVP = next(_derived)  # pump viscous friction [N m s]
P_H_T0P = next(_derived)  # pump constant friction [N m]
P_H_CFM = next(_derived)  # motor pressure-proportional friction [1]
P_H_CVM = next(_derived)  # motor viscous friction [N m s]
P_H_T0M = next(_derived)  # motor constant friction [N m]
P_PB_RATE_ON = next(_derived)  # park brake engage rate: holding torque / engage time [N m/s]
P_PB_RATE_OFF = next(_derived)  # release rate: holding torque / release time [N m/s]
P_E_TQ_FACTOR = next(_derived)  # full-load torque factor: 1, or the engine.derate fault's share
NP = next(_derived)

# ---------------------------------------------------------------- auxiliary outputs y
Y_TID = 0  # engine net torque [N m]
Y_TLOAD = 1  # load torque on the engine (pump + charge pump) [N m]
Y_FUEL_RATE = 2  # [m^3/s]
Y_BSFC = 3  # [kg/J]
Y_WDE = 4  # governor set point [rad/s]
Y_QP = 5  # effective pump flow into A [m^3/s]
Y_TM = 6  # motor torque [N m]
Y_TP = 7  # pump torque [N m]
Y_RELIEF = 8  # 1 when a relief valve passes flow
Y_PCOR = 9  # 1 when the PCOR acts
Y_WGB = 10  # gearbox output speed [rad/s]
Y_TGB = 11  # gearbox output torque [N m]
Y_TF = 12  # front axle drive torque [N m]
Y_TR = 13
Y_SF = 14  # front slip [1]
Y_SR = 15
Y_FF = 16  # front tractive force [N]
Y_FR = 17
Y_ZF = 18  # front normal force [N]
Y_ZR = 19
Y_BF = 20  # applied front brake torque [N m]
Y_BR = 21
Y_FAR = 22  # drag force [N]
Y_EHYD = 23  # hydraulic energy stored [J]
Y_EKIN = 24  # kinetic energy [J]
NY = 25
