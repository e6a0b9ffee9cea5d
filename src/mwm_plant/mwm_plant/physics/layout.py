"""Index layout of the flat arrays the compiled step function works on.

The physics runs on four float64 vectors so that one machine and a batch of machines share
one compiled kernel: ``x`` (state), ``u`` (inputs), ``p`` (parameters, SI) and ``y``
(auxiliary outputs of the last step). Module-level integers are frozen by numba at compile
time, so indexing costs nothing.
"""

from __future__ import annotations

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
P_DT = 0
# engine
P_E_PMAX = 1  # [W]
P_E_WMAX = 2  # rated (maximum) speed [rad/s]
P_E_WIDL = 3  # idle speed [rad/s]
P_E_WMIN = 4  # minimum (stall) speed [rad/s]
P_E_WPEAK = 5  # speed of peak torque [rad/s]
P_E_TRISE = 6  # torque rise (T_peak / T_rated - 1) [1]
P_E_J = 7  # engine + pump inertia [kg m^2]
P_E_TFR = 8  # fuel rack time constant (eq. 4.7) [s]
P_E_BRMAX = 9  # shuffle (maximum engine braking) power at rated speed / P_max [1]
P_E_BRMIN = 10  # shuffle power at minimum speed / P_max [1]
P_E_ETA0 = 11  # indicated efficiency at the best speed (derived from the 210 g/kWh minimum)
P_E_WBEST = 12  # speed of best efficiency [rad/s]
P_E_ETAK = 13  # efficiency fall-off with speed [1]
P_E_LHV = 14  # fuel lower heating value [J/kg]
P_E_RHO = 15  # fuel density [kg/m^3]
P_E_GOV_W0 = 16  # allowed speed difference map: demand speeds (3 points) [rad/s]
P_E_GOV_W1 = 17
P_E_GOV_W2 = 18
P_E_GOV_E0 = 19  # allowed speed difference at those points [rad/s]
P_E_GOV_E1 = 20
P_E_GOV_E2 = 21
# HST
P_H_DP = 22  # pump displacement [m^3/rad]
P_H_DM = 23  # motor displacement [m^3/rad]
P_H_ZMMIN = 24  # motor minimum displacement ratio (mechanical stop)
P_H_BETA = 25  # effective bulk modulus [Pa]
P_H_VLINE = 26  # volume of each line [m^3]
P_H_PCH = 27  # charge pressure [Pa]
P_H_DCH = 28  # charge pump displacement [m^3/rad]
P_H_ETACH = 29  # charge pump total efficiency [1]
P_H_KCV = 30  # check valve conductance [m^3/(s Pa)]
P_H_PREL = 31  # high pressure relief setting (differential) [Pa]
P_H_KREL = 32  # relief valve conductance above cracking [m^3/(s Pa)]
P_H_KLP = 33  # pump internal (cross-port) leakage [m^3/(s Pa)]
P_H_KEP = 34  # pump external (case) leakage per line [m^3/(s Pa)]
P_H_KLM = 35  # motor internal leakage [m^3/(s Pa)]
P_H_KEM = 36  # motor external leakage per line [m^3/(s Pa)]
P_H_CFP = 37  # pump pressure-proportional friction [1] (T = c D_max |dp|)
P_H_CVP = 38  # pump viscous friction [N m s]
P_H_T0P = 39  # pump constant friction [N m]
P_H_CFM = 40
P_H_CVM = 41
P_H_T0M = 42
P_H_WEPS = 43  # speed scale of the friction sign smoothing [rad/s]
P_A_EDC_I0 = 44  # EDC threshold current [A]
P_A_EDC_I1 = 45  # EDC end current [A]
P_A_EDC_IMAX = 46
P_A_EDC_TAU = 47  # pump servo time constant [s]
P_A_EDC_RATE = 48  # pump servo rate limit [1/s]
P_A_D8_I0 = 49  # D8 start current (maximum displacement) [A]
P_A_D8_I1 = 50  # D8 end current (minimum displacement) [A]
P_A_D8_IMAX = 51
P_A_D8_TAU = 52
P_A_D8_RATE = 53
P_A_PCOR = 54  # PCOR start pressure [Pa]
P_A_PCOR_BAND = 55  # PCOR regulation band [Pa]
# gearbox / differential
P_G_I1 = 56
P_G_I2 = 57
P_G_ETA = 58
P_G_TNEUT = 59  # neutral (torque interruption) phase of a shift [s]
P_G_TSYNC = 60  # synchroniser torque at the gearbox input [N m]
P_G_JIN = 61  # motor + gearbox input inertia [kg m^2]
P_D_IF = 62  # final (central differential) ratio
P_D_ETA = 63
P_D_SHARE = 64  # front torque share in the open differential
P_D_LOCKTOL = 65  # speed difference below which the lock engages [rad/s]
# wheels
P_W_R = 66
P_W_J = 67  # per axle [kg m^2]
P_W_SIGMA = 68  # relaxation length [m]
P_W_DAMP = 69  # tyre deflection damping ratio [1]
P_W_TBMAX = 70  # maximum service brake torque per axle [N m]
# body
P_B_M = 71
P_B_LF = 72
P_B_LR = 73
P_B_H = 74
P_B_CX = 75
P_B_S = 76
P_B_RHO = 77
P_B_G = 78
P_B_PX = 79  # payload position ahead of the front axle [m]
P_B_PH = 80  # payload height [m]
P_E_FRMAX = 81  # firing friction power at rated speed / P_max [1]
P_E_FRMIN = 82  # firing friction power at minimum speed / P_max [1]
# park brake (spring-applied, hydraulically released; SAHR), acting at each axle
P_PB_TMAX = 83  # holding torque per axle [N m]
P_PB_RATE_ON = 84  # engage rate: holding torque / engage time [N m/s]
P_PB_RATE_OFF = 85  # release rate: holding torque / release time [N m/s]
# environment envelope (limits.check_environment; not used by the kernel)
P_LIM_PAYLOAD = 86  # maximum payload [kg]
P_LIM_SLOPE = 87  # maximum |slope| [rad]
NP = 88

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
