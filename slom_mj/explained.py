"""Why the differences that remain remain: the known, documented causes (`KNOWN`, each a
one-line reason and its section of the report) and the FAILs not yet explained (`OPEN`:
what is measured, what was ruled out, what is not yet examined).  The report prints both;
`tolerances.basin_known` says which known cause applies to a basin row."""
from __future__ import annotations

from dataclasses import dataclass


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
        "0.344 m where the thesis prints 0.33.  On the thesis's schedule no chapter 4-5 row "
        "reaches it (the hop after the step lands during the retraction first); on the capped "
        "schedule the converge rows and the UDTN rows do."),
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
        "saturation law's up-steps were lower still (0.044, 0.031 m).  The stride schedule does "
        "not move these rows (phase 2 is never capped on these hops).  No reading tried reaches "
        "the printed values, and a closed loop written apart from this project, from the "
        "thesis's text and printed gains, gives the same edges."),
    "ch4_ch5_up_steps": Open(
        ("wheel-lqr, UAN", "wheel-dsmc-gao, UAN", "wheel-optimal, UAN", "wheel-dsmc-sat, UAN", "dual-dsmc-gao, UAN",
         "dual-dsmc-sat, UAN", "dual-pole-thesis, UAN"),
        "The up-steps of chapters 4 and 5",
        "On the thesis's schedule (phase 2 lasts T_a = 0.26 s on every hop), on the reference "
        "engine, under no-saturation: wheel-lqr 0.306 m (thesis 0.29), wheel-dsmc-gao 0.306 m "
        "(0.29), wheel-optimal 0.290 m (0.29, a PASS), wheel-dsmc-sat 0.254 m (0.29), "
        "dual-dsmc-gao 0.275 m (0.30), dual-dsmc-sat 0.265 m (0.29), dual-pole-thesis 0.327 m "
        "(0.31); under converge 0.306-0.313 m, and dual-pole-thesis 0.327 m.  MuJoCo's two "
        "engines give the same edges within 1 mm.  What sets the edge, measured one millimetre "
        "beyond it: for wheel-lqr, wheel-dsmc-gao and dual-pole-thesis under both criteria, and "
        "for every converge row, a landing during the retraction: the hop after the landing on "
        "the step is short (the step took energy), its foot is back on the step before phase "
        "2's T_a ends, and the stride fails at hop 1 (foot_hit_ground in flight phase 2); for "
        "wheel-dsmc-sat, dual-dsmc-gao, dual-dsmc-sat and wheel-optimal under no-saturation, "
        "the rotor's speed limit, 1080 rpm (the run converges, beyond the limit).  Ruled out: "
        "the schedule.  On the capped schedule (phase 2 at most 0.7 T_est, Params().capped(), "
        "this project's default before) the no-saturation edges are wheel-lqr 0.304, "
        "wheel-dsmc-gao 0.289, wheel-optimal 0.278, wheel-dsmc-sat 0.245, dual-dsmc-gao 0.256, "
        "dual-dsmc-sat 0.254 and dual-pole-thesis 0.320 m, all set by the rotor's speed limit, "
        "and every converge row reaches the geometric limit, 0.344 m; with phase 2 ended 10 ms "
        "later (T_a = 0.27 s, the foot 0.335 m up when it ends, as the thesis says, but (4.12)'s "
        "printed B_tau missed by 2.5 %), wheel-lqr's edge is 0.293 m on the thesis's schedule "
        "and 0.298 m on the capped one.  The thesis's numbers lie on both sides of this "
        "project's under every schedule tried (wheel-lqr above 0.29 m, wheel-dsmc-sat and the "
        "chapter 5 sliding laws below), so no one reading of phase 2 reaches them.  Ruled out "
        "as well: the engine; the rotor's speed relative to the body instead of its absolute "
        "speed (0.2 rad/s apart: 0.2 mm of basin)."),
    "ch4_ch5_up_down": Open(
        ("wheel-lqr, UDTN", "wheel-optimal, UDTN", "wheel-dsmc-gao, UDTN", "wheel-dsmc-sat, UDTN",
         "dual-dsmc-gao, UDTN", "dual-dsmc-sat, UDTN"),
        "The up-down steps (UDTN) of chapters 4 and 5",
        "On the thesis's schedule every chapter 4-5 UDTN edge is 0.306-0.313 m under both "
        "criteria (thesis 0.33 m; dual-dsmc-sat 0.29 m; dual-pole-thesis's 0.327 m is a PASS), on "
        "all three engines within 1 mm.  What sets it, one millimetre beyond: the first hop from "
        "the block is short, and its foot comes back to the block's level before phase 2 ends "
        "(foot_hit_ground at hop 1), as on a UAN step: the engines take the ground a hop "
        "leaves from to extend under its flight phases 1 and 2.  On the capped schedule these "
        "rows reached the geometric limit, 0.344 m (KNOWN as up_step_limit), where the thesis "
        "prints its own limit, 0.33 m.  Not measured: a block that ends before the foot comes "
        "down again (only the normal ground under that hop), which the thesis's 0.33 m, at its "
        "own geometric limit, may imply."),
    "compliant_lift": Open(
        ("optimal, UAN",),
        "The compliant engine's up-step of the chapter 3 optimal law",
        "The rigid engines give 0.220 m (the thesis's 0.22); one millimetre beyond, the stance "
        "of hop 5-7 would need the ground to pull on the foot (R_y < 0: foot_lifted).  MuJoCo's "
        "contact lets the foot leave the ground there instead, and return: the runs go on, up "
        "to 0.239 m; at 0.240 m the foot is off for 12 ms (4.4 mm high) in hop 7's stance and "
        "the hopper falls over in that hop.  So this row is the compliant contact's own: a foot "
        "that may leave the ground for a few milliseconds and land again, which the rigid pin "
        "cannot; the thesis's value is the rigid engines'."),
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
        "laws' printed design data are used throughout.  Which limit sets the edge, measured "
        "one millimetre beyond it: the rotor's 1080 rpm for the sliding-mode laws, in the "
        "first stride after the landing for most (hop 1), and for dual-pole-thesis the "
        "retraction clipping at 0 m at hop 1; no run falls.  Ruled out: a limit of the first "
        "landing itself, such as its friction (these engines land without slip, as the thesis "
        "assumes; the hardest landings need a friction ratio |P_x / P_y| of 1.8-2.4): a DAN "
        "and a DUTN step of one height begin with the same landing, and the thesis prints "
        "-0.50 and -0.81 m for wheel-dsmc-sat's, -0.85 and -0.54 m for dual-dsmc-gao's, where "
        "this project's edges are alike (-0.853 / -0.853, -0.872 / -0.872 m).  Noted, not "
        "counted: Table 4.4's DAN entry, -0.50 m for both wheel laws, is also the height of "
        "Fig. 4.5's example run, and the text calls only Fig. 4.6's DUTN heights the 'possible "
        "maximum step size'; here both laws converge within the limits at -0.50 m on both "
        "engines (in 36 and 78 hops), so the printed -0.50 m may be a height they survived "
        "rather than their edge.  No reading tried reaches the printed values; a closed loop "
        "written apart from this project gives the same wheel-dsmc-gao and dual-pole-thesis DAN "
        "edges.  On mujoco-contact, dual-dsmc-sat's DUTN edge is -0.705 m on "
        "the thesis's schedule (-0.821 m on the capped one; the rigid engines -0.824 m on both), "
        "set by the rotor's speed limit."),
}
