"""The outcome of a compiled stride: the status and detail codes and the layout of the info
vector that `stride_core` and `drop_core` fill, and `result`, which turns their arrays into
the `StrideResult` the scipy path builds."""
from __future__ import annotations

import math

import numpy as np

from ...friction import impulse_ratio, jam
from ...schedule import FlightTimes, long_flight
from ...stride import OK, State, StrideResult, Trajectory, failure
from .dop853 import MAX_STEPS

# outcome codes (the order of STATUS) and trajectory phase labels (the order of LABELS)
STATUS = ("ok", "takeoff_into_ground", "no_flight", "fell", "foot_hit_ground",
          "step_too_high", "no_landing", "landing_bounce", "stance_timeout", "foot_lifted",
          "no_progress")
NO_PROGRESS = 10
LABELS = ("flight1", "flight2", "flight3", "stance")
# the info vector stride_core returns (nan: not reached)
(I_T_END, I_E_TO_B, I_E_TO_A, I_E_LD_B, I_E_LD_A, I_T1, I_T2, I_T3, I_TST, I_TD_X, I_TD_Y,
 I_WR_PEAK, I_FRICTION, I_FOOT_H, I_NEXT, I_LAND_Q, I_LAND_QD, I_STANCE_END, I_DETAIL,
 I_DETAIL_VALUE, I_STATUS, I_LAND_LAM) = (0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 20, 24, 28,
                                          32, 33, 34, 35)
# the friction facts of the stance (I_FRICTION: its peak |R_x / R_y|), and the next
# state's foot speed
I_LAND_LAM_END = 37
I_FOOT_VX, I_SLIP_T, I_SLIDE_T, I_FWORK, I_SLIP = range(I_LAND_LAM_END, I_LAND_LAM_END + 5)
N_INFO = I_SLIP + 1     # I_LAND_LAM: minus the landing impulse (2), where the landing pushed
# detail codes: what the reason's parenthesis says
(D_NONE, D_FOOT_VY, D_VYB, D_TUMBLED, D_FLIGHT_PHASE, D_FOOT_H, D_IMPULSE, D_PULL, D_STALLED,
 D_LONG_FLIGHT, D_SWITCHES, D_JAM) = range(12)


def result(info: np.ndarray, rows: np.ndarray, trajectory: bool) -> StrideResult:
    """The StrideResult the scipy path builds, from stride_core's (or drop_core's) arrays."""
    v = info.tolist()              # Python floats, the same values: cheap to read one by one
    status = STATUS[int(v[I_STATUS])]
    present = lambda i: v[i] == v[i]  # noqa: E731   (not nan)
    energies = {k: v[i] for k, i in (
        ("takeoff_before", I_E_TO_B), ("takeoff_after", I_E_TO_A),
        ("landing_before", I_E_LD_B), ("landing_after", I_E_LD_A)) if present(i)}
    times = {k: v[i] for k, i in (
        ("flight1", I_T1), ("flight2", I_T2), ("flight3", I_T3),
        ("stance", I_TST)) if present(i)}
    kw: dict[str, object] = dict(phase_times=times, energies=energies)
    if present(I_WR_PEAK):
        kw["w_r_peak"] = v[I_WR_PEAK]
    if present(I_FOOT_H):
        kw["foot_height_end_phase2"] = v[I_FOOT_H]
    if present(I_TD_X):
        kw["touchdown"] = (v[I_TD_X], v[I_TD_Y])
        kw.update(stance_friction_ratio=v[I_FRICTION], slip_time=v[I_SLIP_T])
        for name, i in (("slide_time", I_SLIDE_T), ("friction_work", I_FWORK), ("slip", I_SLIP)):
            if present(i):
                kw[name] = v[i]
    t_end = v[I_T_END]
    if present(I_LAND_Q):
        kw["landing_state"] = (info[I_LAND_Q:I_LAND_Q + 4].copy(), info[I_LAND_QD:I_LAND_QD + 4].copy())
        kw["touchdown_time"] = float(sum(v[i] for i in (I_T1, I_T2, I_T3) if present(i)))
    if present(I_LAND_LAM):
        kw["landing_impulse_ratio"] = impulse_ratio(v[I_LAND_LAM], v[I_LAND_LAM + 1])
    if status != OK and present(I_STANCE_END):
        kw["stance_end"] = info[I_STANCE_END:I_STANCE_END + 4].copy()
    if trajectory and rows.shape[0]:
        labels = np.array(LABELS)[rows[:, 9].astype(int)]
        kw["trajectory"] = Trajectory(rows[:, 0].copy(), rows[:, 1:5].copy(),
                                      rows[:, 5:9].copy(), labels, rows[:, 10].copy())
    if status == OK:
        state = State(*v[I_NEXT:I_NEXT + 6], foot_vx=v[I_FOOT_VX])  # type: ignore[misc]
        return StrideResult(status=OK, state=state, t_end=t_end, **kw)  # type: ignore[arg-type]
    if int(info[I_DETAIL]) == D_JAM:
        raise jam(v[I_DETAIL_VALUE])
    return failure(status, t_end, _detail(info), **kw)


def _detail(info: np.ndarray) -> str:
    code, v = int(info[I_DETAIL]), float(info[I_DETAIL_VALUE])
    if code == D_STALLED:
        where = ("", "flight phase 1", "flight phase 2", "flight phase 3", "stance")[int(v)]
        return f"in {where}: its step fell below the smallest step, or it took {MAX_STEPS} steps"
    if code == D_LONG_FLIGHT:
        return long_flight(FlightTimes(v, math.nan, math.nan))
    return {D_NONE: "", D_FOOT_VY: f"foot vy={v:.4g} m/s", D_VYB: f"vy_b+={v:.4g} m/s",
            D_TUMBLED: f"tumbled in flight phase {int(v)}",
            D_FLIGHT_PHASE: f"flight phase {int(v)}",
            D_FOOT_H: f"foot {v:+.4f} m relative to the landing ground",
            D_IMPULSE: f"vertical impulse {v:.4g} N s",
            D_PULL: f"R_y < 0 inside the stance at t = {v:.4f} s",
            D_SWITCHES: f"in stance: the foot switched between sticking and sliding {int(v)} times"}[code]
