"""python -m slom_mj.figures: the thesis's figures from both engines, as PNG (matplotlib).

    python -m slom_mj.figures [--out out] [--only NAME ...]

* fixed_point_sequence.png: x_b, y_b, l, theta over six fixed-point strides (Figs. 2.15-2.18);
* in_place_energy.png: energy and angular momentum of in-place hopping (Figs. 2.8, 2.9);
* lqr_initial_response.png: states and input against hop from Delta x0 = [-0.01, 0.1, 0.01]
  for R = 50 ... 250 (Figs. 3.6-3.9);
* dsmc_response.png: the two sliding-mode laws after a UAN step of 0.052 m: states, input
  and sliding variable against hop (Fig. 3.21);
* lqr_step_disturbances.png: the LQR after each of the four steps at the thesis's basin
  (Fig. 3.10); observer_response.png: the predictor and current observers, theta measured,
  after a 0.1 mm UAN step (Fig. 3.11);
* wheel_response.png, dual_response.png: chapters 4 and 5's controllers after a 0.29 m UAN
  and a -0.5 m DAN step.
The reference engine is drawn solid, the MuJoCo engine dashed, on the same axes.
"""
from __future__ import annotations

import argparse
import math
import os

import numpy as np

from . import lagrangian as lg
from .cli import Parser, check_output_folder, entry, negative_values, user_errors
from .outputs import save_figure
from .progress import Progress
from .program import exit_program

ENGINES = ("reference", "mujoco")
STATE_AXES = (r"$\theta$ (rad)", r"$\dot{l}$ (m/s)", r"$\dot{\theta}$ (rad/s)")
STYLE = {"reference": dict(ls="-", lw=1.6), "mujoco": dict(ls="--", lw=1.2)}


def _plt():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def _finish(fig, axes, labels, xlabel, title, out, legend=dict()):
    plt = _plt()
    for ax, lab in zip(axes, labels):
        ax.set_ylabel(lab)
    axes[0].legend(**legend)
    axes[-1].set_xlabel(xlabel)
    fig.suptitle(title)
    fig.tight_layout()
    save_figure(fig, out)
    plt.close(fig)


def sequence(engine_name: str, hops: int = 6, params=None):
    """Open-loop strides from the engine's own fixed point at Delta s = 0.05 m."""
    from .analysis import nominal_fixed_point
    from .closed_loop import open_loop
    rmap, fp = nominal_fixed_point(engine_name, params)
    return open_loop(rmap, fp.x, fp.u, hops).trajectory()


def in_place(engine_name: str, hops: int = 11):
    """Section 2.3's in-place hopping: d = 0, dropped from y_b = 0.8 m, no actuation."""
    from .analysis import ReturnMap
    from .closed_loop import chain, open_loop
    from .engines import make_engine
    from .params import Params
    from .stride import Inputs
    p = Params(d=0.0)
    rmap = ReturnMap(make_engine(engine_name, p), ("ds",), Inputs(0.0))
    drop = rmap.engine.drop(np.array([0.0, 0.8, 0.65, math.pi / 2]), np.zeros(4), trajectory=True)
    strides = [drop] + (open_loop(rmap, drop.state, [0.0], hops - 1).strides if drop.ok else [])
    return chain(strides), p


def fig_fixed_point_sequence(out):
    plt = _plt()
    fig, axes = plt.subplots(4, 1, figsize=(7, 8), sharex=True, dpi=100)
    for name in ENGINES:
        tr = sequence(name)
        for i, ax in enumerate(axes):
            ax.plot(tr.t, tr.q[:, i], label=name, **STYLE[name])
    _finish(fig, axes, ("x_b (m)", "y_b (m)", "l (m)", r"$\theta$ (rad)"), "t (s)",
            r"Fixed point, $\Delta s$ = 0.05 m (Figs. 2.15-2.18)", out)


def fig_in_place_energy(out):
    plt = _plt()
    fig, axes = plt.subplots(2, 1, figsize=(7, 5.5), sharex=True, dpi=100)
    for name in ENGINES:
        tr, p = in_place(name)
        E = [lg.energy(p, q, qd) for q, qd in zip(tr.q, tr.qd)]
        H = [lg.angular_momentum_about_cg(p, q, qd) for q, qd in zip(tr.q, tr.qd)]
        axes[0].plot(tr.t, E, label=name, **STYLE[name])
        flight = np.isin(tr.phase, ["flight1", "flight2", "flight3"])
        axes[1].plot(tr.t[flight], np.array(H)[flight], ".", ms=2, label=name)
    _finish(fig, axes, ("total energy (J)", "angular momentum in flight\n(kg m\u00b2/s)"), "t (s)",
            "In-place hopping, d = 0 (Figs. 2.8, 2.9)", out)


def _closed_loop(engine, controller, terrain=None, x0_dev=None, max_hops=60):
    from .closed_loop import run
    from .controllers import PLANT_INPUTS, build, design_model
    from .terrain import FLAT
    inputs = PLANT_INPUTS[controller] if isinstance(controller, str) else controller.design.inputs
    plant, rmap = design_model(engine, inputs=inputs)
    c = controller if not isinstance(controller, str) else build(controller, engine)
    c.at_setpoint(plant.x_bar, plant.u_bar)
    x0 = None if x0_dev is None else plant.x_bar + np.asarray(x0_dev)
    return run(rmap, c, plant.x_bar, terrain or FLAT, x0=x0, max_hops=max_hops), plant


def fig_lqr_initial_response(out):
    from . import thesis
    from .controllers import design_model
    from .controllers.linear import StateFeedback
    plt = _plt()
    fig, axes = plt.subplots(4, 1, figsize=(7, 8), sharex=True, dpi=100)
    for name in ENGINES:
        plant, _ = design_model(name)
        for R in ((50, 100, 150, 200, 250) if name == "reference" else (200,)):
            res, _ = _closed_loop(name, StateFeedback.lqr(plant, thesis.LQR_Q, R), x0_dev=[-0.01, 0.1, 0.01])
            k = np.arange(res.x.shape[0])
            for i, ax in enumerate(axes[:3]):
                ax.plot(k, res.x[:, i], marker="o", ms=2.5, label=f"{name}, R = {R}", **STYLE[name])
            axes[3].plot(np.arange(res.u.shape[0]), res.u[:, 0], marker="o", ms=2.5, **STYLE[name])
    _finish(fig, axes, (*STATE_AXES, r"u = $\Delta s$ (m)"), "hop k",
            "LQR, Q = diag(1, 1, 10), from Delta x0 = [-0.01, 0.1, 0.01] (Figs. 3.6-3.9)", out,
            dict(fontsize=7, ncol=2))


def fig_dsmc_response(out):
    from .terrain import Terrain
    plt = _plt()
    fig, axes = plt.subplots(5, 1, figsize=(7, 9), sharex=True, dpi=100)
    outcomes = []
    for name in ENGINES:
        for ctrl in ("dsmc-gao", "dsmc-sat"):
            res, _ = _closed_loop(name, ctrl, terrain=Terrain("UAN", 0.052), max_hops=40)
            outcomes.append(f"{ctrl} on {name}: " + (f"falls at hop {res.fail_hop + 1}" if res.fail_hop is not None
                                                     else f"{res.status} in {res.hops} hops"))
            k = np.arange(res.x.shape[0])
            for i, ax in enumerate(axes[:3]):
                ax.plot(k, res.x[:, i], marker="o", ms=2, label=f"{ctrl}, {name}", **STYLE[name])
            axes[3].plot(np.arange(res.u.shape[0]), res.u[:, 0], marker="o", ms=2, **STYLE[name])
            axes[4].plot(np.arange(res.s.shape[0]), res.s, marker="o", ms=2, **STYLE[name])
    _finish(fig, axes, (*STATE_AXES, r"u = $\Delta s$ (m)", "s"), "hop k",
            "DSMC after a UAN step of 0.052 m, the thesis's basin (Fig. 3.21); here:\n"
            + ";  ".join(outcomes[:2]) + "\n" + ";  ".join(outcomes[2:]), out,
            dict(fontsize=7, ncol=2))


def _responses(out, runs, title, n_states: int = 3):
    """States and the first input against hop for each (label, engine, controller,
    terrain) of `runs`; the fate of each run in the title."""
    plt = _plt()
    fig, axes = plt.subplots(n_states + 1, 1, figsize=(7, 2 * (n_states + 1) + 0.3 * len(runs)), sharex=True,
                             dpi=100)
    fates = []
    for label, name, ctrl, terrain in runs:
        res, _ = _closed_loop(name, ctrl, terrain=terrain, max_hops=40)
        fates.append(f"{label}: " + (f"falls at hop {res.fail_hop + 1}" if res.fail_hop is not None
                                     else f"converged in {res.hops} hops" if res.converged
                                     else f"not within 1e-4 after {res.hops} hops"))
        k = np.arange(res.x.shape[0])
        for i, ax in enumerate(axes[:n_states]):
            ax.plot(k, res.x[:, i], marker="o", ms=2, label=label, **STYLE[name])
        axes[n_states].plot(np.arange(res.u.shape[0]), res.u[:, 0], marker="o", ms=2, **STYLE[name])
    labels = (*STATE_AXES, r"$w_r$ (rad/s)")[:n_states] + ("first input",)
    _finish(fig, axes, labels, "hop k", "\n".join([title] + fates), out, dict(fontsize=7, ncol=2))


def fig_lqr_step_disturbances(out):
    from . import thesis
    from .terrain import Terrain
    runs = [(f"{d} {thesis.BASINS['lqr'][d]:+.3f} m, {name}", name, "lqr", Terrain(d, thesis.BASINS["lqr"][d]))
            for name in ENGINES for d in ("UAN", "DAN", "UDTN", "DUTN")]
    _responses(out, runs, "LQR after each step at the thesis's basin (Fig. 3.10)")


def fig_observer_response(out):
    from .terrain import Terrain
    runs = [(f"{c}, {name}", name, c, Terrain("UAN", 1e-4)) for name in ENGINES
            for c in ("predictor-theta", "current-theta")]
    _responses(out, runs, "Observer-based feedback, theta measured, after a 0.1 mm UAN step (Fig. 3.11)")


def fig_wheel_response(out):
    from .terrain import Terrain
    runs = [(f"{c}, {name}", name, c, Terrain("UAN", 0.29)) for name in ENGINES
            for c in ("wheel-lqr", "wheel-dsmc-sat")]
    _responses(out, runs, "The reaction wheel after a 0.29 m UAN step (Tables 4.3, 4.4)", n_states=4)


def fig_dual_response(out):
    from .terrain import Terrain
    runs = [(f"{c}, {name}", name, c, Terrain("DAN", -0.5)) for name in ENGINES
            for c in ("dual-pole-thesis", "dual-dsmc-sat")]
    _responses(out, runs, "Both actuators after a -0.5 m DAN step (section 5.3, Table 5.1)", n_states=4)


FIGURES = {"fixed_point_sequence": fig_fixed_point_sequence, "in_place_energy": fig_in_place_energy,
           "lqr_initial_response": fig_lqr_initial_response, "dsmc_response": fig_dsmc_response,
           "lqr_step_disturbances": fig_lqr_step_disturbances, "observer_response": fig_observer_response,
           "wheel_response": fig_wheel_response, "dual_response": fig_dual_response}


def main(argv=None) -> int:
    ap = Parser(prog="python -m slom_mj.figures", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="out", help="folder for the PNGs (default out; made if missing)")
    ap.add_argument("--only", action="append", choices=sorted(FIGURES), help="just this figure (repeatable)")
    args = ap.parse_args(negative_values(argv))
    with user_errors(ap.prog):
        check_output_folder(args.out, "--out")
        names = list(dict.fromkeys(args.only or FIGURES))
        progress = Progress(True, "figures", "figure", len(names))
        progress.start()
        try:
            for name in names:
                path = os.path.join(args.out, f"{name}.png")
                FIGURES[name](path)
                print(f"wrote {path}")
                progress.tick()
        finally:
            progress.close()
    return 0


def run() -> int:
    """The console script."""
    return entry(main, files=True)


if __name__ == "__main__":
    exit_program(run())
