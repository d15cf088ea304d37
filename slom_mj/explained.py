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
        "criterion they all reach the geometric limit (0.344 m).  Which limit sets the "
        "no-saturation edge, measured one millimetre beyond it: in all five the rotor's speed "
        "limit, 1080 rpm (Table 4.2's gearhead output speed), within the first 3-18 hops; no "
        "input clips (the torque stays below 4 N m).  The rotor's peak speed grows by about "
        "10 rad/s a centimetre of step (wheel-lqr UAN: 98.3 rad/s at 0.29 m, 108.2 at 0.30 m, "
        "113.4 at 0.305 m).  Ruled out: the engine for the chapter 5 laws (MuJoCo gives "
        "dual-dsmc-gao 0.256 m, the same); the rotor's speed relative to the body instead of "
        "its absolute speed (0.2 rad/s apart: 0.2 mm of basin); and any one speed limit, since "
        "the thesis's numbers lie on both sides of this project's (wheel-lqr 0.29 below 0.304 "
        "m, wheel-optimal 0.29 above 0.278 m); and the schedule's end of phase 2: ended 10 ms "
        "later, so that the foot is 0.335 m up then as the thesis says (T_a = 0.27 s, or phase "
        "1 lasting 0.2187 T_est; the controllers designed on that map), the edges move by "
        "7 mm at most and the same way for all (wheel-lqr 0.298 and 0.303 m, wheel-optimal "
        "0.275 and 0.275 m, wheel-dsmc-sat 0.238 and 0.243 m)."),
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
        "rather than their edge."),
}
