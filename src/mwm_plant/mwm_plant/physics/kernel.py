"""The fixed-step kernel: one 1 ms step of the whole powertrain, and run loops.

Order inside a step (semi-implicit, energy-consistent):
 1. actuators (EDC, D8 + PCOR servos), gear shift and differential-lock logic;
 2. engine governor and fuel rack (eqs. 4.4-4.8), engine torque (4.2);
 3. loop pressures, backward Euler with the current shaft speeds (hst.solve_pressures);
 4. pump / motor torques and losses from the new pressures (4.11, 4.15);
 5. tyre deflections and forces, normal forces with load transfer;
 6. axle speeds with brakes / rolling resistance as implicit Coulomb friction, synchroniser;
 7. body speed with the loading force as Coulomb friction; engine speed (4.1);
 8. energy bookkeeping: every work term uses mid-step speeds, so kinetic-energy changes and
    the works of all torques match step by step; the residual published as balance_error is
    the integration error of the hydraulic coupling only.
"""

from __future__ import annotations

import numpy as np

from . import layout as L
from ._jit import njit, njit_parallel, prange
from .body import drag_force, normal_forces
from .driveline import coulomb_1, coulomb_2, transmitted_torque
from .engine import (
    engine_brake_torque,
    friction_torque,
    fuel_mass_rate,
    full_load_torque,
    governor_rack,
)
from .hst import d8_target, edc_target, pcor_ratio, servo, solve_pressures, unit_loss_torque
from .tyre import tyre_step


@njit
def gear_ratio(g: float, p: np.ndarray) -> float:
    return p[L.P_G_I1] if g < 1.5 else p[L.P_G_I2]


@njit
def kinetic_energy(x: np.ndarray, p: np.ndarray) -> float:
    m = p[L.P_B_M] + x[L.X_PAYLOAD]
    jw = p[L.P_W_J]
    return 0.5 * (
        p[L.P_E_J] * x[L.X_WE] ** 2
        + p[L.P_G_JIN] * x[L.X_WM] ** 2
        + jw * (x[L.X_WF] ** 2 + x[L.X_WR] ** 2)
        + m * x[L.X_V] ** 2
    )


@njit
def hydraulic_energy(x: np.ndarray, p: np.ndarray) -> float:
    return p[L.P_H_VLINE] / (2.0 * p[L.P_H_BETA]) * (x[L.X_PA] ** 2 + x[L.X_PB] ** 2)


@njit
def locked_axles(
    w: float, m: float, tau: float, bf: float, br: float, dt: float
) -> tuple[float, float, float, float]:
    """Both axles locked together (diff lock): one Coulomb DOF with the summed brake bounds,
    its impulse shared between the axles by their bounds. Returns (wf', wr', lam_f, lam_r)."""
    wa, lam = coulomb_1(w, m, tau, bf + br, dt)
    btot = bf + br
    lam_f = lam * bf / btot if btot > 0.0 else 0.0
    return wa, wa, lam_f, lam - lam_f


@njit
def init_state(x: np.ndarray, p: np.ndarray) -> None:
    """Machine at rest, engine at idle, charge pressure in both lines, first gear."""
    x[:] = 0.0
    x[L.X_WE] = p[L.P_E_WIDL]
    x[L.X_ZM] = 1.0
    x[L.X_PA] = p[L.P_H_PCH]
    x[L.X_PB] = p[L.P_H_PCH]
    x[L.X_GEAR] = 1.0
    x[L.X_GEAR_TGT] = 1.0
    # rack that holds idle against friction (steady state of the governor)
    w = x[L.X_WE]
    tf = full_load_torque(w, p)
    tfe = friction_torque(w, p)
    x[L.X_RACK] = tfe / (tf + tfe)
    x[L.X_E_KE0] = kinetic_energy(x, p) + hydraulic_energy(x, p)


@njit
def step(x: np.ndarray, u: np.ndarray, p: np.ndarray, y: np.ndarray, tmp: np.ndarray) -> None:
    dt = p[L.P_DT]
    jw = p[L.P_W_J]
    jin = p[L.P_G_JIN]
    r = p[L.P_W_R]
    g = p[L.P_B_G]
    share = p[L.P_D_SHARE]
    eta_gb = p[L.P_G_ETA]
    eta_d = p[L.P_D_ETA]
    eta = eta_gb * eta_d
    stalled = x[L.X_STALLED] > 0.5

    # ---------------------------------------------------------------- 1. actuators
    zp_t = edc_target(u[L.U_IA], u[L.U_IB], p)
    if stalled:
        zp_t = 0.0  # no charge pressure: servo springs centre the swashplate
    zp = servo(x[L.X_ZP], zp_t, p[L.P_A_EDC_TAU], p[L.P_A_EDC_RATE], dt)
    zm_cmd = d8_target(u[L.U_IM], p)
    zm_t = pcor_ratio(zm_cmd, max(x[L.X_PA], x[L.X_PB]), p)
    pcor_on = zm_t > zm_cmd + 1e-9
    zm = servo(x[L.X_ZM], zm_t, p[L.P_A_D8_TAU], p[L.P_A_D8_RATE], dt)
    zm = min(max(zm, p[L.P_H_ZMMIN]), 1.0)
    x[L.X_ZP] = zp
    x[L.X_ZM] = zm

    # gear shift logic
    greq = u[L.U_GEAR_REQ]
    gear = x[L.X_GEAR]
    if greq > 0.5:
        gq = 1.0 if greq < 1.5 else 2.0
        if gear > 0.5 and gq != gear:
            x[L.X_GEAR] = 0.0
            x[L.X_GEAR_TGT] = gq
            x[L.X_SHIFT_T] = 0.0
        elif gear < 0.5 and gq != x[L.X_GEAR_TGT]:
            x[L.X_GEAR_TGT] = gq
    gear = x[L.X_GEAR]
    engaged = gear > 0.5
    if not engaged:
        x[L.X_SHIFT_T] += dt

    # differential lock (dog clutch)
    locked = x[L.X_DIFF] > 0.5
    e_lock = 0.0
    if u[L.U_DIFF_REQ] > 0.5 and not locked:
        if abs(x[L.X_WF] - x[L.X_WR]) <= p[L.P_D_LOCKTOL]:
            ke0 = kinetic_energy(x, p)
            if engaged:
                k0 = gear_ratio(gear, p) * p[L.P_D_IF]
                a = jin * k0 * k0
                m11 = jw + a * share * share
                m12 = a * share * (1.0 - share)
                m22 = jw + a * (1.0 - share) * (1.0 - share)
                wa = ((m11 + m12) * x[L.X_WF] + (m12 + m22) * x[L.X_WR]) / (m11 + 2 * m12 + m22)
                x[L.X_WM] = k0 * wa
            else:
                wa = 0.5 * (x[L.X_WF] + x[L.X_WR])
            x[L.X_WF] = wa
            x[L.X_WR] = wa
            x[L.X_DIFF] = 1.0
            locked = True
            e_lock = ke0 - kinetic_energy(x, p)
    elif u[L.U_DIFF_REQ] <= 0.5 and locked:
        x[L.X_DIFF] = 0.0
        locked = False

    # ---------------------------------------------------------------- 2. engine
    we = x[L.X_WE]
    w_de = min(max(u[L.U_WREQ], p[L.P_E_WIDL]), p[L.P_E_WMAX])
    if stalled:
        rack = 0.0
        t_id = 0.0
        t_fe = 0.0
        mdot = 0.0
    else:
        fr_pd = governor_rack(we, w_de, p)
        rack = x[L.X_RACK] + (fr_pd - x[L.X_RACK]) * (1.0 - np.exp(-dt / p[L.P_E_TFR]))
        t_full = full_load_torque(we, p) * p[L.P_E_TQ_FACTOR]  # < 1: engine.derate fault
        t_fr = friction_torque(we, p)
        t_co = rack * (t_full + t_fr)
        t_fe = t_fr + engine_brake_torque(we, w_de, p)  # all the engine's own losses
        t_id = t_co - t_fe
        mdot = fuel_mass_rate(we, t_co, p)
    x[L.X_RACK] = rack

    # ---------------------------------------------------------------- 3. pressures
    dp_disp = p[L.P_H_DP] * zp
    dm_disp = p[L.P_H_DM] * zm
    wm = x[L.X_WM]
    s_a = dp_disp * we - dm_disp * wm
    pa0 = x[L.X_PA]
    pb0 = x[L.X_PB]
    pc = 0.0 if stalled else p[L.P_H_PCH]  # no charge pump without the engine
    solve_pressures(pa0, pb0, s_a, pc, dt, p, tmp)
    pa = tmp[0]
    pb = tmp[1]
    q_rab = tmp[2]
    q_rba = tmp[3]
    q_ca = tmp[4]
    q_cb = tmp[5]
    x[L.X_PA] = pa
    x[L.X_PB] = pb
    dpl = pa - pb

    # ---------------------------------------------------------------- 4. unit torques
    tl_p = unit_loss_torque(we, dpl, p[L.P_H_CFP], p[L.P_H_CVP], p[L.P_H_T0P], p[L.P_H_DP], p)
    t_pump = dp_disp * dpl + tl_p
    t_charge = p[L.P_H_DCH] * p[L.P_H_PCH] / p[L.P_H_ETACH] if not stalled else 0.0
    tl_m = unit_loss_torque(wm, dpl, p[L.P_H_CFM], p[L.P_H_CVM], p[L.P_H_T0M], p[L.P_H_DM], p)
    t_motor = dm_disp * dpl - tl_m

    # ---------------------------------------------------------------- 5. tyres, loads
    v = x[L.X_V]
    m = p[L.P_B_M] + x[L.X_PAYLOAD]
    slope = u[L.U_SLOPE]
    f_ar = drag_force(v, p)
    fzf, fzr = normal_forces(x[L.X_PAYLOAD], slope, x[L.X_ACC], f_ar, p)
    c1, c2, c3 = u[L.U_C1], u[L.U_C2], u[L.U_C3]
    wf0 = x[L.X_WF]
    wr0 = x[L.X_WR]
    tyre_step(x[L.X_UF], wf0, v, fzf, c1, c2, c3, jw, 0.5 * m, dt, p, tmp)
    x[L.X_UF] = tmp[0]
    slip_f = tmp[1]
    ff = tmp[2]
    tyre_step(x[L.X_UR], wr0, v, fzr, c1, c2, c3, jw, 0.5 * m, dt, p, tmp)
    x[L.X_UR] = tmp[0]
    slip_r = tmp[1]
    fr = tmp[2]

    # ---------------------------------------------------------------- 6. axles
    # park brake: the springs apply it unless release pressure is on; the torque ramps
    # to the holding torque within the engage time and back to 0 within the release time
    tpk = x[L.X_PARK_T]
    if u[L.U_PARK_REL] > 0.5:
        tpk = max(tpk - p[L.P_PB_RATE_OFF] * dt, 0.0)
    else:
        tpk = min(tpk + p[L.P_PB_RATE_ON] * dt, p[L.P_PB_TMAX])
    x[L.X_PARK_T] = tpk
    fres = u[L.U_FR]
    tbf = u[L.U_TBF] + tpk  # service + park brake act on the same axle as Coulomb friction
    tbr = u[L.U_TBR] + tpk
    rrf = fzf * fres * r
    rrr = fzr * fres * r
    bf = tbf + rrf
    br = tbr + rrr
    wm0 = wm
    e_sync = 0.0
    wm_free = 0.0
    wf_free = 0.0
    wr_free = 0.0
    synced = False
    t_ax = 0.0
    k = 0.0
    if engaged:
        k = gear_ratio(gear, p) * p[L.P_D_IF]
        t_ax = transmitted_torque(t_motor, wm0, k, eta)
        if locked:
            mm = 2.0 * jw + jin * k * k
            wf1, wr1, lam_f, lam_r = locked_axles(wf0, mm, t_ax - (ff + fr) * r, bf, br, dt)
        else:
            a = jin * k * k
            wf1, wr1, lam_f, lam_r = coulomb_2(
                wf0,
                wr0,
                jw + a * share * share,
                a * share * (1.0 - share),
                jw + a * (1.0 - share) * (1.0 - share),
                share * t_ax - ff * r,
                (1.0 - share) * t_ax - fr * r,
                bf,
                br,
                dt,
            )
        wm1 = k * (share * wf1 + (1.0 - share) * wr1) if not locked else k * wf1
    else:
        # motor side free; axle side without the gearbox input
        wm1 = wm0 + dt * t_motor / jin
        if locked:
            wf1, wr1, lam_f, lam_r = locked_axles(wf0, 2.0 * jw, -(ff + fr) * r, bf, br, dt)
        else:
            wf1, lam_f = coulomb_1(wf0, jw, -ff * r, bf, dt)
            wr1, lam_r = coulomb_1(wr0, jw, -fr * r, br, dt)
        if x[L.X_SHIFT_T] >= p[L.P_G_TNEUT]:
            # synchroniser: implicit Coulomb coupling at the gearbox input
            kn = gear_ratio(x[L.X_GEAR_TGT], p) * p[L.P_D_IF]
            if locked:
                w_in = wf1
                meff = 1.0 / (2.0 * jw)
            else:
                w_in = share * wf1 + (1.0 - share) * wr1
                meff = (share * share + (1.0 - share) * (1.0 - share)) / jw
            dv = wm1 - kn * w_in
            lam_eq = dv / (1.0 / jin + kn * kn * meff)
            lim = p[L.P_G_TSYNC] * dt
            done = abs(lam_eq) <= lim
            lam_s = lam_eq if done else (lim if lam_eq > 0.0 else -lim)
            ke_a = 0.5 * (jin * wm1 * wm1 + jw * (wf1 * wf1 + wr1 * wr1))
            wm_free, wf_free, wr_free = wm1, wf1, wr1
            wm1 -= lam_s / jin
            if locked:
                wf1 += kn * lam_s / (2.0 * jw)
                wr1 = wf1
            else:
                wf1 += kn * lam_s * share / jw
                wr1 += kn * lam_s * (1.0 - share) / jw
            e_sync = ke_a - 0.5 * (jin * wm1 * wm1 + jw * (wf1 * wf1 + wr1 * wr1))
            synced = True
            if done:
                x[L.X_GEAR] = x[L.X_GEAR_TGT]
                x[L.X_SHIFT_T] = 0.0
                if locked:
                    wm1 = kn * wf1
                else:
                    wm1 = kn * (share * wf1 + (1.0 - share) * wr1)
    x[L.X_WF] = wf1
    x[L.X_WR] = wr1
    x[L.X_WM] = wm1

    # ---------------------------------------------------------------- 7. body, engine
    f_grav = m * g * np.sin(slope)
    v1, lam_load = coulomb_1(v, m, ff + fr - f_grav - f_ar, u[L.U_FLOAD], dt)
    x[L.X_V] = v1
    x[L.X_ACC] = (v1 - v) / dt
    vm = 0.5 * (v + v1)
    x[L.X_POS] += vm * dt
    x[L.X_DIST] += abs(vm) * dt

    we1 = we + dt * (t_id - t_pump - t_charge) / p[L.P_E_J]
    if stalled:
        we1 = 0.0
    wem = 0.5 * (we + we1)
    e_stall = 0.0
    if not stalled and we1 < p[L.P_E_WMIN]:
        # stall: the engine stops; its flywheel energy is absorbed by engine friction
        x[L.X_STALLED] = 1.0
        x[L.X_STALL_COUNT] += 1.0
        e_stall = 0.5 * p[L.P_E_J] * we1 * we1
        we1 = 0.0
    x[L.X_WE] = we1

    # ---------------------------------------------------------------- 8. energy
    if synced:
        # work terms over the step before the synchroniser impulse (booked as e_sync)
        wmm = 0.5 * (wm0 + wm_free)
        wfm = 0.5 * (wf0 + wf_free)
        wrm = 0.5 * (wr0 + wr_free)
    else:
        wmm = 0.5 * (wm0 + wm1)
        wfm = 0.5 * (wf0 + wf1)
        wrm = 0.5 * (wr0 + wr1)
    x[L.X_E_FUEL] += mdot * p[L.P_E_LHV] * dt
    x[L.X_FUEL] += mdot / p[L.P_E_RHO] * dt
    x[L.X_E_ENG] += t_id * wem * dt - e_stall
    x[L.X_E_ENGFR] += t_fe * wem * dt + e_stall
    q_lp = p[L.P_H_KLP] * dpl
    q_lm = p[L.P_H_KLM] * dpl
    e_pump = (tl_p * wem + q_lp * dpl + p[L.P_H_KEP] * (pa * pa + pb * pb)) * dt
    e_motor = (tl_m * wmm + q_lm * dpl + p[L.P_H_KEM] * (pa * pa + pb * pb)) * dt
    x[L.X_E_PUMP] += e_pump
    x[L.X_E_MOTOR] += e_motor
    e_line = (
        (q_rab + q_rba) * abs(dpl)
        + (pc - pa) * q_ca
        + (pc - pb) * q_cb
        + t_charge * wem
        - pc * (q_ca + q_cb)
    ) * dt
    x[L.X_E_LINE] += e_line
    if engaged:
        pw = t_motor * wmm  # motor shaft power into the gearbox
        if t_motor * wm0 >= 0.0:
            e_gb = abs(pw) * (1.0 - eta_gb)
            e_df = abs(pw) * eta_gb * (1.0 - eta_d)
        else:
            pax = abs(t_ax * wmm / k)
            e_df = pax * (1.0 - eta_d)
            e_gb = pax * eta_d * (1.0 - eta_gb)
        x[L.X_E_GB] += e_gb * dt
        x[L.X_E_DIFF] += e_df * dt
    x[L.X_E_GB] += e_sync
    x[L.X_E_DIFF] += e_lock
    x[L.X_E_SLIP] += (ff * (wfm * r - vm) + fr * (wrm * r - vm)) * dt
    # friction impulses on the axles: split brake / rolling by their share of the bound
    e_fric_f = lam_f * wfm
    e_fric_r = lam_r * wrm
    sb_f = tbf / bf if bf > 0.0 else 0.0
    sb_r = tbr / br if br > 0.0 else 0.0
    x[L.X_E_BRAKE] += e_fric_f * sb_f + e_fric_r * sb_r
    x[L.X_E_ROLL] += e_fric_f * (1.0 - sb_f) + e_fric_r * (1.0 - sb_r)
    x[L.X_E_DRAG] += f_ar * vm * dt
    x[L.X_E_LOAD] += lam_load * vm
    x[L.X_E_POT] += f_grav * vm * dt
    if abs(dpl) > p[L.P_H_PREL]:
        x[L.X_RELIEF_T] += dt
    x[L.X_TIME] += dt

    # payload change: picking up conserves momentum, the lost kinetic energy is loading work
    pay = u[L.U_PAYLOAD]
    if pay != x[L.X_PAYLOAD]:
        m_old = p[L.P_B_M] + x[L.X_PAYLOAD]
        m_new = p[L.P_B_M] + pay
        v_old = x[L.X_V]
        v_new = v_old * m_old / m_new if m_new > m_old else v_old
        x[L.X_E_LOAD] += 0.5 * m_old * v_old * v_old - 0.5 * m_new * v_new * v_new
        x[L.X_V] = v_new
        x[L.X_PAYLOAD] = pay

    # ---------------------------------------------------------------- outputs
    y[L.Y_TID] = t_id
    y[L.Y_TLOAD] = t_pump + t_charge
    y[L.Y_FUEL_RATE] = mdot / p[L.P_E_RHO]
    pe = t_id * we1
    y[L.Y_BSFC] = mdot / pe if pe > 1.0 else 0.0
    y[L.Y_WDE] = w_de
    y[L.Y_QP] = dp_disp * we - q_lp - p[L.P_H_KEP] * pa
    y[L.Y_TM] = t_motor
    y[L.Y_TP] = t_pump
    y[L.Y_RELIEF] = 1.0 if (q_rab + q_rba) > 0.0 else 0.0
    y[L.Y_PCOR] = 1.0 if pcor_on else 0.0
    if x[L.X_GEAR] > 0.5:
        y[L.Y_WGB] = x[L.X_WM] / gear_ratio(x[L.X_GEAR], p)
        y[L.Y_TGB] = transmitted_torque(t_motor, wm0, gear_ratio(x[L.X_GEAR], p), eta_gb)
    else:
        y[L.Y_WGB] = p[L.P_D_IF] * (share * wf1 + (1.0 - share) * wr1)
        y[L.Y_TGB] = 0.0
    if engaged and not locked:
        y[L.Y_TF] = share * t_ax
        y[L.Y_TR] = (1.0 - share) * t_ax
    elif engaged:
        # locked: each axle transmits what its own wheel needs
        y[L.Y_TF] = jw * (wf1 - wf0) / dt + ff * r + lam_f / dt
        y[L.Y_TR] = t_ax - y[L.Y_TF]
    else:
        y[L.Y_TF] = 0.0
        y[L.Y_TR] = 0.0
    y[L.Y_SF] = slip_f
    y[L.Y_SR] = slip_r
    y[L.Y_FF] = ff
    y[L.Y_FR] = fr
    y[L.Y_ZF] = fzf
    y[L.Y_ZR] = fzr
    # service brake torque applied (its share of the service + park brake torque)
    tsf = u[L.U_TBF]
    tsr = u[L.U_TBR]
    y[L.Y_BF] = min(abs(lam_f) / dt, tbf) * (tsf / tbf) if tsf > 0.0 else 0.0
    y[L.Y_BR] = min(abs(lam_r) / dt, tbr) * (tsr / tbr) if tsr > 0.0 else 0.0
    y[L.Y_FAR] = f_ar
    y[L.Y_EHYD] = hydraulic_energy(x, p)
    y[L.Y_EKIN] = kinetic_energy(x, p)


@njit
def run(x: np.ndarray, u: np.ndarray, p: np.ndarray, y: np.ndarray, n: int) -> None:
    """Advance one machine by n steps with constant inputs."""
    tmp = np.zeros(8)
    for _ in range(n):
        step(x, u, p, y, tmp)


@njit_parallel
def run_batch(x: np.ndarray, u: np.ndarray, p: np.ndarray, y: np.ndarray, n: int) -> None:
    """Advance many machines (rows) by n steps each, in parallel over the rows."""
    for i in prange(x.shape[0]):
        tmp = np.zeros(8)
        xi = x[i]
        ui = u[i]
        pi = p[i]
        yi = y[i]
        for _ in range(n):
            step(xi, ui, pi, yi, tmp)
