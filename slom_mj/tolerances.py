"""How closely each number the thesis prints is reproduced, and why: the one source that the
tests and the reproduction report (`python -m slom_mj.report`) both read, so they cannot
disagree.  `thesis.py` holds the numbers; this module the tolerances and the known reasons.

A check passes when |value - thesis| <= max(abs, rel * |thesis|), entry by entry.  Where a
difference beyond the tolerance has a known, documented cause, the report marks it KNOWN
with the reason; any other difference is a FAIL.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .explained import KNOWN, OPEN, Known, Open  # noqa: F401  (the known causes, here for callers)


@dataclass(frozen=True)
class Tol:
    """|value - thesis| <= max(abs, rel * |thesis|) entry by entry; `why`: the justification."""

    rel: float = 0.0
    abs: float = 0.0
    why: str = ""

    def bound(self, expected) -> np.ndarray:
        return np.maximum(self.abs, self.rel * np.abs(np.asarray(expected, dtype=float)))

    def ok(self, value, expected) -> bool:
        diff = np.abs(np.asarray(value, dtype=float) - np.asarray(expected, dtype=float))
        return bool(np.all(diff <= self.bound(expected)))


_DIGITS = ("the thesis prints 5-6 significant digits, from MATLAB's ode45 at 1e-6 and interp1 "
           "event location: up to 8e-4 relative in thetadot")
_MUJOCO_STANCE = ("MuJoCo's stride (rigid impacts from its own M and J, the pinned stance by RK4, "
                  "flight second order) is within 1e-8 of the reference's at 0.5 ms, so the same "
                  "bound as the reference engine's")

_CONTACT = ("MuJoCo's own contact is first order in the timestep (its friction acts on velocities, "
            "its impacts take 2-3 steps): one stride from the fixed point is 3e-4 off the reference's "
            "at 0.5 ms")

# check -> design source or engine -> tolerance.  "thesis": computed from the thesis's own
# printed (A, B), so only its rounding separates the two.
TOL: dict[str, dict[str, Tol]] = {
    "fixed_points": {   # Table 2.3: the fixed points, 15 rows
        "reference": Tol(rel=1e-3, why=_DIGITS),
        "mujoco": Tol(rel=1e-3, why=_DIGITS + "; " + _MUJOCO_STANCE),
        "mujoco-contact": Tol(rel=2e-3, why=_DIGITS + "; " + _CONTACT + ", and its fixed points are within "
                              "9e-4 (relative) of the reference's, the largest at Delta s = 0.15 m"),
    },
    "open_loop_eigenvalues": {   # Table 2.7: the open-loop eigenvalues, 15 rows
        "reference": Tol(rel=5e-3, abs=5e-4, why="0.5 %, with 5e-4 absolute where an eigenvalue is small "
                         "(lambda_2 crosses 0 near Delta s = 0.045 m; the same band scatters 2-4e-4)"),
        "mujoco": Tol(rel=5e-3, abs=5e-4, why="as on the reference engine, with the same band: "
                      + _MUJOCO_STANCE),
        "mujoco-contact": Tol(rel=7e-3, abs=5e-4, why="0.7 %: " + _CONTACT + "; its eigenvalues are within "
                              "0.6 % of the reference's (the largest difference, 0.47 %, in lambda_2 at "
                              "Delta s = 0.01 m)"),
    },
    "linear_model": {  # (2.20): A and B at Delta s = 0.05 m
        "reference": Tol(rel=5e-3, abs=2e-3, why="0.5 %, 2e-3 absolute for entries below 0.4 (the printed "
                         "4 decimals and the ode45 map)"),
        "mujoco": Tol(rel=5e-3, abs=2e-3, why="as on the reference engine: " + _MUJOCO_STANCE),
        "mujoco-contact": Tol(rel=5e-3, abs=2e-3, why="as on the reference engine: the compliant map's A "
                              "and B are within 0.16 % of the reference's"),
    },
    "lqr_gain": {      # (3.7): K_p and the closed-loop poles
        "thesis": Tol(rel=1e-2, why="dlqr on the printed (A, B): 4-digit rounding"),
        "reference": Tol(rel=5e-3, abs=1e-3, why="dlqr on the engine's own (A, B), which is within 0.5 %"),
        "mujoco": Tol(rel=5e-3, abs=1e-3, why="dlqr on MuJoCo's own (A, B), which is within 0.5 %"),
        "mujoco-contact": Tol(rel=5e-3, abs=1e-3, why="dlqr on the compliant map's (A, B), which is within 0.5 %"),
    },
    "observer_gains": {   # Table 3.1: the observer gains
        "thesis": Tol(rel=1e-2, why="placement on the printed (A, C A): 4-digit rounding"),
    },
    "switching_vector": {   # T and the switching vector G of 3.5.3
        "thesis": Tol(rel=1e-2, abs=2e-3, why="from the printed (A, B): 4-digit rounding"),
    },
    "torque_input_matrix": {   # Table 4.1: B of the torque per profile
        "reference": Tol(rel=2e-2, abs=1e-4, why="2 %, 1e-4 absolute: the printed 4 decimals of small entries, "
                         "and the thesis's phase-2 timing, which it does not print"),
        "mujoco": Tol(rel=2e-2, abs=1e-4, why="as on the reference engine: the torque acts in flight, "
                      "where MuJoCo is second order"),
        "mujoco-contact": Tol(rel=2e-2, abs=1e-4, why="as on the reference engine: the torque acts in flight; "
                              "the compliant stance moves B by 0.2 % at most"),
    },
    "wheel_lqr_gain": {     # (4.15): K_p
        "thesis": Tol(rel=1e-2, abs=2e-4, why="dlqr on the printed (A_e, B_e): 4-digit rounding"),
    },
    "wheel_lqr_poles": {   # (4.15): the closed-loop poles of that gain
        "thesis": Tol(abs=2e-3, why="the closed-loop poles of that gain, printed to 4 decimals"),
    },
    "wheel_switching_vector": {   # 4.5: G of the wheel's sliding surface
        "thesis": Tol(rel=5e-3, abs=1e-3, why="1e-3 absolute (2e-4 of the largest entry): the second entry "
                      "is printed -0.0060 and comes out -0.0053 from the 4-decimal poles"),
    },
    "disturbance_bound": {   # 3.5.3: the disturbance bound, by the thesis's own algorithm on each map
        "reference": Tol(rel=0.1, why="10 %: a bound, used with a margin (K = gamma + 2e-3)"),
        "mujoco": Tol(rel=0.1, why="10 %: a bound, used with a margin (K = gamma + 2e-3)"),
        "mujoco-contact": Tol(rel=0.1, why="10 %: a bound, used with a margin (K = gamma + 2e-3)"),
    },
    "dual_pole_gain": {   # (5.9): our gain's entries beside the printed ones
        "ours": Tol(rel=1e-2, why="1 %: the printed 4 decimals, were the placement unique"),
    },
    "dual_pole_poles": {   # (5.9): the closed-loop poles of a gain placing 0.5, 0.6, 0.2
        "thesis": Tol(abs=2e-3, why="the printed gain's 4 decimals move the poles by up to 2e-3"),
    },
    "dual_sliding_pole": {    # (5.4): the sliding pole of a switching matrix on the printed (A, B)
        "thesis": Tol(abs=1e-3, why="1e-3: the printed G gives 0.6004 (its own 4-decimal rounding moves "
                      "that by 5e-5; the rest is the rounding of the printed A and B it was designed on)"),
    },
    "dual_sliding_surface": {  # (5.4): the printed G's sliding line against ours
        "thesis": Tol(abs=1e-3, why="1e-3 rad: the two lines differ by 3e-4 rad, the printed G's "
                      "4-decimal rounding moves its line by 1e-4"),
    },
}


# Section 2.3's Tests 1-6 (python -m slom_mj.validate): per engine, the bound on each check,
# about ten times what is measured (or the rounding floor where the check is exact algebra).
# Reference: DOP853 at rtol 1e-10 keeps the energy (about 33 J) to 3e-14 J over a flight
# phase and 9e-9 J over the stance, the CG within 5e-11 m of its parabola and the angular
# momentum to 3e-10; impact maps and the closed-form take-off length are linear algebra
# (rounding: 1e-12 relative).  MuJoCo (pinned): its impacts are rigid, from its own mass
# matrix and foot Jacobian (3e-14 relative); its flight is second order with the leg
# tracked and no constraint active (energy 3e-13 J over a phase, the CG within 8e-10 m of
# its parabola, the angular momentum 1.2e-8); its stance is RK4 on the pinned-foot model
# (energy 5e-9 J); the natural take-off length is found by root-finding on the stance's
# interpolant (exact to rounding).  mujoco-contact, about twice each measured value at
# 0.5 ms: flight phases 1 and 3 hold the leg with the latch, a soft joint equality (energy
# 2.6e-7 J, the CG 1e-7 m off its parabola, the angular momentum 8e-7); the stance's contact
# damps and creeps (1.8e-3 J of 33 J); the soft landing loses 0.11-0.17 % less than the
# rigid impact, the stop's soft take-off 5e-7 (relative) more; the contact releases the
# foot 2.5e-4 m after the closed form's length (its force reaches 0 while the foot is still
# pressed in).  thesis_natural: the thesis prints 0.6534 m; the closed form
# L_0 + m_l g / K_s gives 0.65347 m: one unit of the last printed digit (it truncates).
TESTS_TOL = {
    "reference": dict(energy_flight=1e-12, energy_stance=1e-7, loss_rel=1e-12, landing_loss_rel=1e-12,
                      ballistic=1e-9, natural=1e-12, momentum=3e-9, thesis_natural=1e-4),
    "mujoco": dict(energy_flight=1e-11, energy_stance=5e-8, loss_rel=1e-12, landing_loss_rel=1e-12,
                   ballistic=1e-8, natural=1e-12, momentum=1e-7, thesis_natural=1e-4),
    "mujoco-contact": dict(energy_flight=1e-6, energy_stance=4e-3, loss_rel=5e-6, landing_loss_rel=3.5e-3,
                           ballistic=3e-7, natural=5e-4, momentum=2e-6, thesis_natural=5e-4),
}
# J: the thesis prints 0.441 for the in-place drop; the closed form m_l g h gives 0.4410 with
# its g = 9.8 and 0.4415 with ours (9.81): the 4.5e-4 J of g plus half a printed unit
THESIS_DROP_TOL = 1e-3


def basin_tol(thesis_value: float, resolution: float) -> Tol:
    """A basin agrees when it is within the search's resolution plus one unit of the
    thesis's last printed digit (it prints 0.043 and 0.22 alike)."""
    text = f"{abs(thesis_value):.4g}"
    # the tables print at least two decimals (0.30 and 0.80 are stored as 0.3 and 0.8)
    decimals = max(2, len(text.split(".")[1]) if "." in text else 0)
    unit = 10.0 ** -decimals
    return Tol(abs=resolution + unit + 1e-12,
               why=f"the resolution ({resolution:g} m) plus the thesis's last printed digit ({unit:g} m)")


def basin_known(row: dict, thesis_value: float, criterion: str, resolution: float,
                twin: dict | None = None) -> str | None:
    """The KNOWN reason (a key of KNOWN) that explains a basin row's difference from the
    thesis, or None.  `row`: a row of the basin search; `twin`: the same controller,
    disturbance and engine under the no-saturation criterion.  A converge row whose input
    clips is KNOWN as `criterion` only where its twin agrees with the thesis (or is itself
    KNOWN): only then does the criterion explain the difference."""
    if row.get("all_max_hops"):
        return "chattering"
    if at_up_step_limit(row, thesis_value, resolution):
        return "up_step_limit"     # both at their geometric limits
    if (criterion == "converge" and row.get("best_clipped") and abs(row["height"]) > abs(thesis_value)
            and twin is not None
            and (basin_tol(thesis_value, resolution).ok(twin["height"], thesis_value)
                 or basin_known(twin, thesis_value, "no-saturation", resolution) is not None)):
        return "criterion"
    return None


def at_up_step_limit(row: dict, thesis_value: float, resolution: float) -> bool:
    """Both basins at their geometric limits: the row's up-step basin within the band below
    the height of the foot when phase 2 ends, and the thesis's at its own limit.  The one
    rule for the report (KNOWN `up_step_limit`) and the basin tool's reason column."""
    limit = row.get("up_step_limit")
    return (limit is not None and row["height"] > 0 and thesis_value >= UP_STEP_LIMIT_THESIS
            and row["height"] >= limit - max(resolution, UP_STEP_LIMIT_BAND) - 1e-12)


UP_STEP_LIMIT_THESIS = 0.325   # m: basins the thesis prints at its own limit ("about 0.335 m")
UP_STEP_LIMIT_BAND = 0.005      # m: a basin this close below the foot's height is at the limit (the
                                # foot clears the step's edge by millimetres as it sweeps forward)
