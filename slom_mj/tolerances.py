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
    "table_2_3": {   # fixed points, 15 rows
        "reference": Tol(rel=1e-3, why=_DIGITS),
        "mujoco": Tol(rel=1e-3, why=_DIGITS + "; " + _MUJOCO_STANCE),
        "mujoco-contact": Tol(rel=2e-3, why=_DIGITS + "; " + _CONTACT + ", and its fixed points are within "
                              "9e-4 (relative) of the reference's, the largest at Delta s = 0.15 m"),
    },
    "table_2_7": {   # open-loop eigenvalues, 15 rows
        "reference": Tol(rel=5e-3, abs=5e-4, why="0.5 %, with 5e-4 absolute where an eigenvalue is small "
                         "(lambda_2 crosses 0 near Delta s = 0.045 m; the same band scatters 2-4e-4)"),
        "mujoco": Tol(rel=5e-3, abs=5e-4, why="as on the reference engine, with the same band: "
                      + _MUJOCO_STANCE),
        "mujoco-contact": Tol(rel=7e-3, abs=5e-4, why="0.7 %: " + _CONTACT + "; its eigenvalues are within "
                              "0.6 % of the reference's (the largest difference, 0.47 %, in lambda_2 at "
                              "Delta s = 0.01 m)"),
    },
    "linear_220": {  # (2.20): A and B at Delta s = 0.05 m
        "reference": Tol(rel=5e-3, abs=2e-3, why="0.5 %, 2e-3 absolute for entries below 0.4 (the printed "
                         "4 decimals and the ode45 map)"),
        "mujoco": Tol(rel=5e-3, abs=2e-3, why="as on the reference engine: " + _MUJOCO_STANCE),
        "mujoco-contact": Tol(rel=5e-3, abs=2e-3, why="as on the reference engine: the compliant map's A "
                              "and B are within 0.16 % of the reference's"),
    },
    "lqr_37": {      # (3.7): K_p and the closed-loop poles
        "thesis": Tol(rel=1e-2, why="dlqr on the printed (A, B): 4-digit rounding"),
        "reference": Tol(rel=5e-3, abs=1e-3, why="dlqr on the engine's own (A, B), which is within 0.5 %"),
        "mujoco": Tol(rel=5e-3, abs=1e-3, why="dlqr on MuJoCo's own (A, B), which is within 0.5 %"),
        "mujoco-contact": Tol(rel=5e-3, abs=1e-3, why="dlqr on the compliant map's (A, B), which is within 0.5 %"),
    },
    "table_3_1": {   # observer gains
        "thesis": Tol(rel=1e-2, why="placement on the printed (A, C A): 4-digit rounding"),
    },
    "canonical_353": {   # T and the switching vector G of 3.5.3
        "thesis": Tol(rel=1e-2, abs=2e-3, why="from the printed (A, B): 4-digit rounding"),
    },
    "table_4_1": {   # B of the torque per profile
        "reference": Tol(rel=2e-2, abs=1e-4, why="2 %, 1e-4 absolute: the printed 4 decimals of small entries, "
                         "and the thesis's phase-2 timing, which it does not print"),
        "mujoco": Tol(rel=2e-2, abs=1e-4, why="as on the reference engine: the torque acts in flight, "
                      "where MuJoCo is second order"),
        "mujoco-contact": Tol(rel=2e-2, abs=1e-4, why="as on the reference engine: the torque acts in flight; "
                              "the compliant stance moves B by 0.2 % at most"),
    },
    "lqr_415": {     # (4.15): K_p
        "thesis": Tol(rel=1e-2, abs=2e-4, why="dlqr on the printed (A_e, B_e): 4-digit rounding"),
    },
    "lqr_415_poles": {
        "thesis": Tol(abs=2e-3, why="the closed-loop poles of that gain, printed to 4 decimals"),
    },
    "switching_45": {   # 4.5: G of the wheel's sliding surface
        "thesis": Tol(rel=5e-3, abs=1e-3, why="1e-3 absolute (2e-4 of the largest entry): the second entry "
                      "is printed -0.0060 and comes out -0.0053 from the 4-decimal poles"),
    },
    "gamma_353": {   # 3.5.3: the disturbance bound, by the thesis's own algorithm on each map
        "reference": Tol(rel=0.1, why="10 %: a bound, used with a margin (K = gamma + 2e-3)"),
        "mujoco": Tol(rel=0.1, why="10 %: a bound, used with a margin (K = gamma + 2e-3)"),
        "mujoco-contact": Tol(rel=0.1, why="10 %: a bound, used with a margin (K = gamma + 2e-3)"),
    },
    "dual_59_gain": {   # (5.9): our gain's entries beside the printed ones
        "ours": Tol(rel=1e-2, why="1 %: the printed 4 decimals, were the placement unique"),
    },
    "dual_59_poles": {   # (5.9): the closed-loop poles of a gain placing 0.5, 0.6, 0.2
        "thesis": Tol(abs=2e-3, why="the printed gain's 4 decimals move the poles by up to 2e-3"),
    },
    "dual_54_pole": {    # (5.4): the sliding pole of a switching matrix on the printed (A, B)
        "thesis": Tol(abs=1e-3, why="1e-3: the printed G gives 0.6004 (its own 4-decimal rounding moves "
                      "that by 5e-5; the rest is the rounding of the printed A and B it was designed on)"),
    },
    "dual_54_surface": {  # (5.4): the printed G's sliding line against ours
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


@dataclass(frozen=True)
class Known:
    """A known, documented cause of a difference: a one-line reason and its section."""

    line: str
    title: str
    text: str


KNOWN: dict[str, Known] = {
    "criterion": Known(
        "its input clips, and under the no-saturation criterion the same cell agrees with the thesis",
        "Basins and the no-saturation criterion",
        "The thesis's basin tables are basins within the operating limits.  Counted with the "
        "convergence criterion (3.6) alone, a run whose retraction clips at 0 or 0.2 m (or whose "
        "torque reaches 4 N m) may still converge, and the hopper survives larger steps (the "
        "LQR's DUTN basin is -0.085 m, against the printed -0.065 m).  Under the no-saturation "
        "criterion (a run whose input ever reaches its limit, or whose rotor exceeds 1080 rpm, "
        "fails) the LQR column of Table 3.3 is reproduced exactly.  A converge row is marked "
        "KNOWN for this reason only where the same controller, disturbance and engine under "
        "no-saturation passes (or is itself KNOWN): there the clipping is what makes the "
        "difference.  Where the no-saturation row fails too, the converge row is a FAIL."),
    "gamma": Known(
        "with 3.5.3's own switching vector the algorithm gives 0.0965; the printed 0.31 is its bound "
        "for 4.5's vector (next row)",
        "The disturbance bound gamma of 3.5.3",
        "gamma is the largest |G dx| over one stride from the fixed point for each step height "
        "in -0.75:0.01:0.33.  With chapter 3's switching vector G = [0.5052, -0.0173, 0.3369] "
        "that algorithm gives 0.0965 (at H = -0.75 m) on the rigid-body model; with chapter 4's "
        "switching vector (4.5) it gives 0.308 on the wheel's map (0.307 with the printed vector), "
        "the printed 0.31.  So the thesis printed the wheel's gamma in 3.5.3 and used it again "
        "in 4.5 and 5.4 ('as mentioned in Section 3.5.3, gamma = 0.31').  The thesis's "
        "saturation laws run on their printed K and phi, which need no gamma; this project's "
        "variants dsmc-sat-deadbeat and wheel-dsmc-sat-deadbeat use the computed bound."),
    "square_wave": Known(
        "the thesis gives no formula for its square wave; a zero-mean +tau/-tau wave gives about a third",
        "Table 4.1's square wave",
        "The thesis does not print its quadratic and square-wave profiles.  Its quadratic column "
        "is two thirds of the step column (a profile of mean 2/3 tau), which this project "
        "uses.  A zero-mean square wave (+tau for half of phase 2, then -tau) gives about "
        "[0.028, 0.009, 0.073], not the printed [0.0798, 0.0191, 0.2411]; no simple profile "
        "was found that gives the printed column."),
    "non_unique": Known(
        "multi-input pole placement is not unique: another gain places the same poles",
        "The non-unique (5.9), and the scale of (5.4)",
        "With two inputs, many gains place the poles 0.5, 0.6, 0.2; scipy's robust placement "
        "returns a different one than the printed (5.9).  The report compares the closed-loop "
        "poles, which are unique, and shows the gains side by side; dual-pole-thesis runs the "
        "printed gain, dual-pole this project's.  The switching matrix of (5.4) is a different "
        "matter: its sliding line (the null space of G) is unique for the pole 0.6, and the "
        "printed G and one scaled to G B = I share it (3e-4 rad apart); they differ in scale "
        "(the printed G B is about [[-12.06, -0.15], [0, 0.48]]), which sets what the printed "
        "eps, q, K and phi act on.  The chapter 5 sliding laws run on the printed G."),
    "chattering": Known(
        "every run chatters beyond the band the law's convergence is judged in",
        "Gao's chattering",
        "Gao's reaching law (section 3.5.2) keeps s in its quasi-sliding band |s_i| <= "
        "2 eps_i tau / (2 - q_i tau) and the state in a small limit cycle, so the 1e-4 "
        "criterion (3.6) is never met.  Its runs converge here when they stay for 10 hops within "
        "5e-3 (5e-2 rad/s for w_r), or within the band the law's own quasi-sliding band implies "
        "(QSMB_i / |G_i|) where that is wider.  Measured after a 1 cm UAN step on the rigid-body "
        "model: chapter 3's law chatters with s +-7.6e-5 and max|x - xbar| near 3e-3 (its own "
        "band 2.5e-4); chapter 5's on the printed G of (5.4) with ldot +-5.9e-3 m/s inside its "
        "band of 1.1e-2.  A row is KNOWN for this reason only when every run of its search "
        "reached max_hops."),
    "up_step_limit": Known(
        "the geometric up-step limit: the foot is 0.344 m up when phase 2 ends (thesis: about 0.335 m)",
        "The geometric 0.344 m up-step limit",
        "No controller can land on a step higher than the foot when the retraction ends.  With "
        "this project's stride schedule the foot is 0.3449 m above the take-off ground then "
        "(the thesis says about 0.335 m); ending phase 2 about 10 ms later would give 0.335 m "
        "but miss (4.12)'s printed B_tau by 2.5 %.  Up-step basins that reach the limit read "
        "0.344 m where the thesis prints 0.33."),
}

@dataclass(frozen=True)
class Open:
    """A difference that stays a FAIL: the rows it covers ("controller, disturbance") and
    what was tried and ruled out, so a reader sees the work, not only the gap."""

    rows: tuple
    title: str
    text: str


OPEN: dict[str, Open] = {
    "ch3_up_steps": Open(
        ("dsmc-gao, UAN", "dsmc-gao, UDTN", "dsmc-sat, UAN", "dsmc-sat, UDTN"),
        "Table 3.4's up-steps of the sliding-mode laws",
        "Both laws come out near the LQR (UAN 0.048 and 0.052 m, UDTN 0.032 and 0.033 m: on "
        "both engines under the converge criterion, and the same under no-saturation on the "
        "reference engine; the LQR's 0.044 / 0.031 m match Table 3.3), "
        "below the printed 0.052 / 0.066 and 0.035 / 0.044 m.  Beyond the edge every run falls the "
        "same way: after landing on the step the law asks for a negative retraction to shed "
        "the energy the step added, the input clips at Delta s = 0 and the hopper loses its "
        "hop within about nine strides.  Ruled out, on the reference engine at 1 mm: the design "
        "model (on the printed (A, B) of (2.20) the edges are the same), max_hops (400 hops: "
        "the same), islands beyond the edge (every height up to 0.075 m UAN and 0.050 m UDTN "
        "falls), Gao's chatter band (1e-2 instead of 5e-3: the same) and the engine (MuJoCo "
        "gives the same edges under the converge criterion).  With this project's earlier K and phi (dsmc-sat-deadbeat) the "
        "saturation law's up-steps were lower still (0.044, 0.031 m)."),
    "ch4_ch5_up_steps": Open(
        ("wheel-lqr, UAN", "wheel-optimal, UAN", "wheel-dsmc-sat, UAN", "dual-dsmc-gao, UAN", "dual-dsmc-sat, UAN"),
        "The up-steps of chapters 4 and 5 below the geometric limit",
        "Under no-saturation on the reference engine: wheel-lqr 0.304 m (thesis 0.29), "
        "wheel-optimal 0.278 m (0.29), wheel-dsmc-sat 0.245 m (0.29; its printed K, phi of 4.5: "
        "with K, phi by (3.43) from the computed gamma, wheel-dsmc-sat-deadbeat, it reaches 0.301 "
        "m), dual-dsmc-gao 0.256 m (0.30), dual-dsmc-sat 0.254 m (0.29).  Under the converge "
        "criterion they all reach the geometric limit (0.344 m), so the edge is where an input "
        "first reaches its limit (the rotor's 4 N m or 1080 rpm, or the retraction's 0 m).  "
        "Ruled out: the engine for the chapter 5 laws (MuJoCo gives dual-dsmc-gao 0.256 m, the "
        "same).  Not examined here: which limit ends each run first, and the thesis's own "
        "foot height at the end of phase 2 ('about 0.335 m', 1 cm below this project's), "
        "which moves where the retraction's schedule puts the landing."),
    "ch4_ch5_down_steps": Open(
        ("wheel-dsmc-gao, DAN", "wheel-dsmc-sat, DAN", "wheel-dsmc-sat, DUTN", "dual-pole-thesis, DAN",
         "dual-pole-thesis, DUTN", "dual-dsmc-gao, DAN", "dual-dsmc-gao, DUTN", "dual-dsmc-sat, DAN",
         "dual-dsmc-sat, DUTN"),
        "Deeper down-steps than the thesis's in chapters 4 and 5",
        "Under no-saturation on the reference engine the hopper survives deeper steps than "
        "printed: wheel-dsmc-gao DAN -0.641 m (thesis -0.50), wheel-dsmc-sat -0.853 / -0.853 m "
        "(-0.50 / -0.81), dual-pole-thesis -0.859 / -0.859 m (-0.80 / -0.75), dual-dsmc-gao "
        "-0.872 / -0.872 m (-0.85 / -0.54), dual-dsmc-sat -0.836 / -0.824 m (-0.81 / -0.50); "
        "MuJoCo gives the same DAN edges where checked (dual-dsmc-sat -0.836 m).  The "
        "laws' printed design data are used throughout.  Not yet examined: the landing's "
        "friction (these engines land without slip, as the thesis assumes, while a hard "
        "landing below about -0.45 m needs a friction ratio |P_x / P_y| near 2 or more, which "
        "Params.mu can bound)."),
}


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
