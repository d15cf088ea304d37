"""The recipes of chapters 3-5, each registered under the name the command-line tools
accept.  A controller named as the thesis names it is built from the design data the thesis
prints (`slom_mj.thesis`): the weights, poles and bounds, and where the thesis prints them,
the Taylor model of 4.4, the saturation laws' K and phi and the switching matrix of (5.4).
The project's own variants carry names of their own and no thesis basin: `dsmc-sat-deadbeat`
and `wheel-dsmc-sat-deadbeat` (K and phi by (3.43) from the gamma computed on the design
engine), `wheel-optimal-own` (the Taylor model computed on the design engine),
`wheel-optimal-wr` (a rotor speed bound), `dual-pole` (scipy's placement),
`dual-dsmc-gao-unit` and `dual-dsmc-sat-unit` (a switching matrix scaled to G B = I)."""
from __future__ import annotations

import numpy as np

from slom_mj import thesis

from .linear import ObserverFeedback, StateFeedback, lqr_gain, placement_gain
from .mpc import RecedingHorizon
from .registry import DesignContext, register
from .sliding import GaoDSMC, SaturationDSMC, switching_matrix, switching_vector
from .taylor import OptimalFeedback, TaylorModel

CH3, CH4, CH5 = ("ds",), ("tau",), ("ds", "tau")
W_R_BOUND = 40.0   # rad/s: wheel-optimal-wr admits no input that takes |w_r| beyond this


def lqr_poles(design, Q, R) -> np.ndarray:
    """Closed-loop poles of the discrete LQR with weights (Q, R) on the design."""
    K = lqr_gain(design.A, design.B, Q, R)
    return np.linalg.eigvals(design.A - design.B @ K)


def dominant(poles, k: int) -> np.ndarray:
    """The k poles of largest modulus, sorted by real part (the sliding surface's poles)."""
    return np.sort(np.asarray(poles)[np.argsort(-np.abs(poles))[:k]].real)


# --- chapter 3: the linear actuator ---------------------------------------------------------

@register("lqr", inputs=CH3, chapter=3)
def lqr(ctx: DesignContext):
    """Discrete LQR of (3.7)."""
    return StateFeedback.lqr(ctx.design, thesis.LQR_Q, thesis.LQR_R, name="lqr")


@register("pole", inputs=CH3, chapter=3)
def pole(ctx: DesignContext):
    """Pole placement at the LQR's closed-loop poles (3.2.1): the same gain."""
    poles = lqr_poles(ctx.design, thesis.LQR_Q, thesis.LQR_R)
    return StateFeedback.pole_placement(ctx.design, poles, name="pole")


def _observer(kind: str, measured: str):
    def recipe(ctx: DesignContext):
        K = lqr_gain(ctx.design.A, ctx.design.B, thesis.LQR_Q, thesis.LQR_R)
        return ObserverFeedback(ctx.design, K, measured, thesis.OBSERVER_POLES, kind=kind, name=ctx.name)
    recipe.__doc__ = f"The LQR of (3.7) on a {kind} observer measuring {measured} (Table 3.1)."
    return recipe


for _kind, _measured in (("current", "theta"), ("current", "ldot"), ("current", "thetadot"),
                         ("predictor", "theta")):
    register(f"{_kind}-{_measured}", inputs=CH3, chapter=3)(_observer(_kind, _measured))


@register("optimal", inputs=CH3, chapter=3)
def optimal(ctx: DesignContext):
    """Taylor-series optimal state feedback of 3.4.3 with the cost (3.23)."""
    return OptimalFeedback(ctx.design, ctx.taylor(), thesis.OPTIMAL_W, thesis.OPTIMAL_BOUNDS, name="optimal")


def dsmc_switching(ctx: DesignContext, Q, R, k: int) -> np.ndarray:
    """The switching vector whose sliding dynamics have the k dominant LQR(Q, R) poles."""
    G, _, _ = switching_vector(ctx.design.A, ctx.design.B, dominant(lqr_poles(ctx.design, Q, R), k))
    return G.reshape(1, -1)


@register("dsmc-gao", inputs=CH3, chapter=3)
def dsmc_gao(ctx: DesignContext):
    """Discrete sliding mode, Gao's reaching law (3.35)-(3.36); surface on the two dominant
    LQR poles (3.5.3)."""
    G = dsmc_switching(ctx, thesis.LQR_Q, thesis.LQR_R, 2)
    return GaoDSMC(ctx.design, G, **thesis.GAO_LAW, name=ctx.name)


@register("dsmc-sat", inputs=CH3, chapter=3)
def dsmc_sat(ctx: DesignContext):
    """Discrete sliding mode, saturation reaching law (3.38)-(3.41) with the printed
    K = 0.7021, phi = 1.701 of 3.5.3 (gamma = 0.31 as printed)."""
    G = dsmc_switching(ctx, thesis.LQR_Q, thesis.LQR_R, 2)
    return SaturationDSMC(ctx.design, G, thesis.DISTURBANCE_BOUND, eps=thesis.SATURATION_EPS, name=ctx.name,
                          **thesis.SATURATION_LAW)


@register("dsmc-sat-deadbeat", inputs=CH3, chapter=3, variant_of="dsmc-sat")
def dsmc_sat_deadbeat(ctx: DesignContext):
    """This project's variant of dsmc-sat: gamma by the algorithm of 3.5.3 on the design
    engine and K, phi from it by (3.43) with equality (K / phi near 1: dead-beat inside the
    boundary layer)."""
    G = dsmc_switching(ctx, thesis.LQR_Q, thesis.LQR_R, 2)
    return SaturationDSMC(ctx.design, G, ctx.gamma(G), eps=thesis.SATURATION_EPS, name=ctx.name)


# --- chapter 4: the reaction wheel ----------------------------------------------------------

@register("wheel-lqr", inputs=CH4, chapter=4)
def wheel_lqr(ctx: DesignContext):
    """Discrete LQR of (4.15) on the augmented state [x, w_r]."""
    return StateFeedback.lqr(ctx.design, thesis.WHEEL_LQR_Q, thesis.WHEEL_LQR_R, name=ctx.name)


@register("wheel-optimal", inputs=CH4, chapter=4)
def wheel_optimal(ctx: DesignContext):
    """Taylor-series optimal feedback (4.16) on the three-state model, with the D1, D2
    printed in 4.4 beside the design's (A, B)."""
    model = TaylorModel.printed(ctx.design3, thesis.WHEEL_TAYLOR_D1_T, thesis.WHEEL_TAYLOR_D2_T)
    return OptimalFeedback(ctx.design3, model, thesis.WHEEL_OPTIMAL_W, thesis.WHEEL_TORQUE_BOUNDS, name=ctx.name)


@register("wheel-optimal-own", inputs=CH4, chapter=4, variant_of="wheel-optimal")
def wheel_optimal_own(ctx: DesignContext):
    """This project's variant of wheel-optimal: (4.16) on the Taylor model computed on the
    design engine (central differences), which lacks the printed D2's large torque terms."""
    return OptimalFeedback(ctx.design3, ctx.taylor(), thesis.WHEEL_OPTIMAL_W, thesis.WHEEL_TORQUE_BOUNDS,
                           name=ctx.name)


@register("wheel-optimal-wr", inputs=CH4, chapter=4)
def wheel_optimal_wr(ctx: DesignContext):
    """The optimal feedback (4.16) admitting only inputs that keep |w_r| within 40 rad/s,
    with w_r(k+1) = w_r(k) + B_e[3] du (4.8), so the rotor speed cannot drift (4.17)."""
    return OptimalFeedback(ctx.design3, ctx.taylor(), thesis.WHEEL_OPTIMAL_W, thesis.WHEEL_TORQUE_BOUNDS,
                           name=ctx.name, w_r_bound=W_R_BOUND, w_r_gain=float(ctx.design.B[3, 0]))


@register("wheel-dsmc-gao", inputs=CH4, chapter=4)
def wheel_dsmc_gao(ctx: DesignContext):
    """Sliding mode of 4.5, Gao's law; surface on the three dominant poles of (4.15)."""
    G = dsmc_switching(ctx, thesis.WHEEL_LQR_Q, thesis.WHEEL_LQR_R, 3)
    return GaoDSMC(ctx.design, G, **thesis.GAO_LAW, name=ctx.name)


@register("wheel-dsmc-sat", inputs=CH4, chapter=4)
def wheel_dsmc_sat(ctx: DesignContext):
    """Sliding mode of 4.5, the saturation law with the printed K = 0.3120, phi = 1.7601
    of 4.5 (gamma = 0.31 as printed)."""
    G = dsmc_switching(ctx, thesis.WHEEL_LQR_Q, thesis.WHEEL_LQR_R, 3)
    return SaturationDSMC(ctx.design, G, thesis.DISTURBANCE_BOUND, eps=thesis.SATURATION_EPS, name=ctx.name,
                          **thesis.WHEEL_SATURATION_LAW)


@register("wheel-dsmc-sat-deadbeat", inputs=CH4, chapter=4, variant_of="wheel-dsmc-sat")
def wheel_dsmc_sat_deadbeat(ctx: DesignContext):
    """This project's variant of wheel-dsmc-sat: gamma by the algorithm of 3.5.3 on the
    design engine and K, phi from it by (3.43) with equality."""
    G = dsmc_switching(ctx, thesis.WHEEL_LQR_Q, thesis.WHEEL_LQR_R, 3)
    return SaturationDSMC(ctx.design, G, ctx.gamma(G), eps=thesis.SATURATION_EPS, name=ctx.name)


# --- chapter 5: both actuators --------------------------------------------------------------

@register("dual-pole", inputs=CH5, chapter=5, variant_of="dual-pole-thesis")
def dual_pole(ctx: DesignContext):
    """Placement of [0.5, 0.6, 0.2] (5.3) by scipy's robust method: multi-input placement is
    not unique, so this gain differs from the printed (5.9)."""
    d3 = ctx.design3
    return StateFeedback(d3, placement_gain(d3.A, d3.B, thesis.DUAL_POLES), name=ctx.name).require_stable()


@register("dual-pole-thesis", inputs=CH5, chapter=5)
def dual_pole_thesis(ctx: DesignContext):
    """The printed gain (5.9)."""
    return StateFeedback(ctx.design3, thesis.DUAL_GAIN, name=ctx.name).require_stable()


def _dual_switching(ctx: DesignContext) -> np.ndarray:
    """The switching matrix on the design's (A, B) with the sliding pole 0.6 of 5.4,
    scaled to G B = I (this project's own variants)."""
    G, _, _ = switching_matrix(ctx.design3.A, ctx.design3.B, thesis.DUAL_SLIDING_POLE)
    return G


@register("dual-dsmc-gao", inputs=CH5, chapter=5)
def dual_dsmc_gao(ctx: DesignContext):
    """Sliding mode of 5.4 on the printed switching matrix G of (5.4), Gao's law with the
    thesis's per-input eps and q (chosen for that G's scale)."""
    return GaoDSMC(ctx.design3, thesis.DUAL_SWITCHING_MATRIX, **thesis.DUAL_GAO_LAW, name=ctx.name)


@register("dual-dsmc-gao-unit", inputs=CH5, chapter=5, variant_of="dual-dsmc-gao")
def dual_dsmc_gao_unit(ctx: DesignContext):
    """This project's variant of dual-dsmc-gao: the same sliding surface (pole 0.6) with G
    scaled to G B = I, about 12 times the printed G's rows, under the printed eps and q."""
    return GaoDSMC(ctx.design3, _dual_switching(ctx), **thesis.DUAL_GAO_LAW, name=ctx.name)


@register("dual-dsmc-sat", inputs=CH5, chapter=5)
def dual_dsmc_sat(ctx: DesignContext):
    """Sliding mode of 5.4 on the printed switching matrix G of (5.4), the saturation law
    with the thesis's printed K, phi and gamma."""
    return SaturationDSMC(ctx.design3, thesis.DUAL_SWITCHING_MATRIX, thesis.DISTURBANCE_BOUND, name=ctx.name,
                          **thesis.DUAL_SATURATION_LAW)


@register("dual-dsmc-sat-unit", inputs=CH5, chapter=5, variant_of="dual-dsmc-sat")
def dual_dsmc_sat_unit(ctx: DesignContext):
    """This project's variant of dual-dsmc-sat: G scaled to G B = I, under the printed K,
    phi and gamma."""
    return SaturationDSMC(ctx.design3, _dual_switching(ctx), thesis.DISTURBANCE_BOUND, name=ctx.name,
                          **thesis.DUAL_SATURATION_LAW)


# --- beyond the thesis: a controller that knows its limits (6.2.5) --------------------------

MPC_HORIZON = 5    # hops; with the LQR's terminal cost, unconstrained it is the LQR for any


def _box(ctx: DesignContext, inputs) -> tuple[np.ndarray, np.ndarray]:
    p = ctx.params
    lo = np.array([0.0 if n == "ds" else -p.tau_max for n in inputs])
    hi = np.array([p.ds_max if n == "ds" else p.tau_max for n in inputs])
    return lo, hi


@register("mpc", inputs=CH3, chapter=3)
def mpc(ctx: DesignContext):
    """Receding-horizon control with the box 0 <= Delta s <= ds_max, the LQR's weights (3.7)
    and its Riccati terminal cost: the LQR wherever the box is not reached."""
    return RecedingHorizon(ctx.design, thesis.LQR_Q, thesis.LQR_R, *_box(ctx, CH3), MPC_HORIZON, name=ctx.name)


@register("wheel-mpc", inputs=CH4, chapter=4)
def wheel_mpc(ctx: DesignContext):
    """Receding-horizon control of the wheel with |tau| <= tau_max and the weights of (4.15)."""
    return RecedingHorizon(ctx.design, thesis.WHEEL_LQR_Q, thesis.WHEEL_LQR_R, *_box(ctx, CH4), MPC_HORIZON,
                           name=ctx.name)


@register("dual-mpc", inputs=CH5, chapter=5)
def dual_mpc(ctx: DesignContext):
    """Receding-horizon control of both inputs on the three-state model, with the LQR weight
    of (3.7) on the state and R = diag(200, 5000) ((3.7)'s and (4.15)'s) on the inputs."""
    return RecedingHorizon(ctx.design3, thesis.LQR_Q, np.diag([thesis.LQR_R, thesis.WHEEL_LQR_R]),
                           *_box(ctx, CH5), MPC_HORIZON, name=ctx.name)
