"""The compliant landing's and stance's steps in Python: phase2.c's slom_contact_land (the
landing impact's steps, until the foot has stopped, then the stance's) and
slom_contact_stance (the stance's steps after the impact), in the same operations and order,
bit-identical (`tests/test_mujoco_contact.py`); and with a natural take-off, the stance that
ends where the normal force does, which only Python runs.  The layouts of their numbers are
phase2.c's: the K_ and KL_ inputs, the C_ and L_ outputs."""
from __future__ import annotations

import math

import numpy as np

from .devices import Devices
from .log import StrideLog

# phase2.c's slom_contact_stance (and slom_contact_land): its inputs k (K_ names) and its outputs (C_ names)
K_N = 9
C_CODE, C_STEPS, C_FR, C_PEN, C_HOP, C_AIR, C_STRETCH, C_LONGEST, C_NEFC, C_T0, C_Q0 = range(11)
C_V0 = C_Q0 + 5
C_N = C_V0 + 5
CONTACT_TAKEOFF, CONTACT_TIMEOUT, CONTACT_FELL, CONTACT_LIFTED = 1, 2, 3, 4
CONTACT_NATURAL = 5   # (the Python loop's alone) a natural take-off: the normal force has ended
# phase2.c's slom_contact_land: k's further inputs (KL_ names) and the further outputs (L_)
KL_VZ_TD, KL_DT, KL_SITE, KL_N_IMPACT, KL_NF, KL_IMPACT0, KL_N = range(K_N, K_N + 7)
LAND_NF_MAX = 8
L_IMPACT_N, L_IMPACT_END, L_NF, L_F = range(C_N, C_N + 4)
L_Q3 = L_F + 2 * LAND_NF_MAX
L_V3, L_A3 = L_Q3 + 5, L_Q3 + 10
L_END = L_A3 + 5      # (the Python loop's alone) where a natural take-off's force ended: l, theta
L_SIZE = L_A3 + 5     # the C call's outputs


def _stance_step(dev: Devices, log: StrideLog, run: np.ndarray, fn_min: float) -> tuple[np.ndarray, float]:
    """One step of the landing or the stance (phase2.c's contact_step): the state before it
    kept in `run`, the step, the penetration's peak and the time without contact (in all,
    in the present stretch, and the longest) counted into `run`; returns the contact's
    force (normal, tangential, tangential: zeros without contact) and |tangential| / normal
    (0 without contact or a normal force below fn_min), in phase2.c's arithmetic."""
    d = dev.data
    run[C_Q0:C_Q0 + 5] = d.qpos
    run[C_V0:C_V0 + 5] = d.qvel
    run[C_T0] = d.time
    log.step("stance")
    f = dev.sensors.contact_force()
    f_n = f_t = 0.0
    if d.ncon:
        depth = -float(d.contact.dist[0])
        depth = 0.0 if depth < 0.0 else depth
        if depth > run[C_PEN]:
            run[C_PEN] = depth
        f_n, f_t = float(f[0]), math.sqrt(float(f[1]) * float(f[1]) + float(f[2]) * float(f[2]))
    if f_n <= 0.0:
        run[C_AIR] += dev.model.opt.timestep
        run[C_STRETCH] += dev.model.opt.timestep
        if run[C_STRETCH] > run[C_LONGEST]:
            run[C_LONGEST] = run[C_STRETCH]
    else:
        run[C_STRETCH] = 0.0
    return f, (f_t / f_n if f_n >= fn_min else 0.0)


def _checks(dev: Devices, run: np.ndarray, k: np.ndarray) -> int:
    """The checks after a step, the take-off's aside (phase2.c's contact_checks): the stance
    past its time limit, the pitch outside (0, pi), a stretch without contact beyond
    LIFT_TIME (the foot's height above its touchdown height counted into `run` before, its
    peak); the code that ends the stance, or 0."""
    d = dev.data
    if d.time - k[5] > k[6]:
        return CONTACT_TIMEOUT
    if not 0 < d.qpos[int(k[1])] < math.pi:
        return CONTACT_FELL
    h = dev.sensors.foot()[1] - float(k[4])
    if h > run[C_HOP]:
        run[C_HOP] = h
    return CONTACT_LIFTED if run[C_STRETCH] > k[7] else 0


def land_python(dev: Devices, log: StrideLog, k: np.ndarray, run: np.ndarray, natural_takeoff: bool) -> None:
    """phase2.c's slom_contact_land in Python: the landing impact's steps, until the foot
    has stopped, then the stance's (`_stance_python`); with `natural_takeoff`, the whole
    stance in this loop, which ends where the normal force does (CONTACT_NATURAL, the leg's
    length and the pitch there in run[L_END:])."""
    d, p, dt = dev.data, dev.params, float(k[KL_DT])
    i_leg, i_pitch, n_imp, nf = int(k[0]), int(k[1]), int(k[KL_N_IMPACT]), int(k[KL_NF])
    n, impact, impact_done, code = 0, int(k[KL_IMPACT0]), False, 0
    f_prev = l_prev = 0.0
    while not impact_done or natural_takeoff:
        f, ratio = _stance_step(dev, log, run, float(k[8]))
        n += 1
        f_n = float(f[0])
        if n <= nf:
            run[L_F + 2 * (n - 1):L_F + 2 * n] = f_n, _tangential_x(dev, f)
        if n == n_imp:
            run[L_Q3:L_Q3 + 5], run[L_V3:L_V3 + 5], run[L_A3:L_A3 + 5] = d.qpos, d.qvel, d.qacc
        vz = abs(dot(dev.impacts.foot_jacobian(d.qpos)[1], d.qvel + 0.5 * dt * d.qacc))
        if vz <= 0.01 * float(k[KL_VZ_TD]) and impact == 0:
            impact = n
        impact_done = n >= nf and impact > 0
        run[L_IMPACT_N], run[L_IMPACT_END], run[L_NF] = n, impact, min(n, nf)
        if natural_takeoff:
            # the contact force of a step belongs to the positions it started from
            l_n = float(run[C_Q0 + i_leg]) + p.L_to
            if n > n_imp and f_n <= 0.0:
                w = f_prev / (f_prev - f_n)
                run[L_END:L_END + 2] = l_prev + w * (l_n - l_prev), run[C_Q0 + i_pitch]
                code = CONTACT_NATURAL
                break
            f_prev, l_prev = f_n, l_n
        elif d.qpos[i_leg] >= 0.0 and (run[C_Q0 + i_leg] < 0.0 or (n >= n_imp and d.qvel[i_leg] > 0)):
            code = CONTACT_TAKEOFF     # l reaches L_to from below (or, landed at the stop, the leg extends)
            break
        code = _checks(dev, run, k)
        if code:
            break
        if n > n_imp:       # the stance's friction, after the impact
            run[C_FR] = ratio if ratio > run[C_FR] else run[C_FR]
    else:
        _stance_python(dev, log, k, run)
        run[C_STEPS] += n
        return
    run[C_CODE], run[C_STEPS] = code, n


def dot(a, b) -> float:
    """The sum of a[i] b[i], term by term in order (phase2.c's arithmetic)."""
    s = 0.0
    for x, y in zip(np.asarray(a, dtype=float).tolist(), np.asarray(b, dtype=float).tolist()):
        s += x * y
    return s


def _stance_python(dev: Devices, log: StrideLog, k: np.ndarray, run: np.ndarray) -> None:
    """phase2.c's slom_contact_stance in Python: the stance's steps after the landing impact,
    each checked and counted, until the take-off, the time limit, a fall or a lift."""
    d = dev.data
    i_leg = int(k[0])
    steps, code = 0, 0
    while True:
        _, ratio = _stance_step(dev, log, run, float(k[8]))
        steps += 1
        if d.qpos[i_leg] >= 0.0 and (run[C_Q0 + i_leg] < 0.0 or d.qvel[i_leg] > 0):
            code = CONTACT_TAKEOFF
            break
        code = _checks(dev, run, k)
        if code:
            break
        run[C_FR] = ratio if ratio > run[C_FR] else run[C_FR]
    run[C_CODE], run[C_STEPS] = code, steps


def _tangential_x(dev: Devices, f) -> float:
    """The contact force's tangential part along the world's x (f in the contact's frame)."""
    d = dev.data
    if not d.ncon:
        return 0.0
    frame = d.contact.frame[0]
    return float(f[1] * frame[3] + f[2] * frame[6])
