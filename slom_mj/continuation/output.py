"""The branch as a table, as JSON, and as a figure."""
from __future__ import annotations

import numpy as np

from .. import thesis
from ..outputs import save_figure
from ..params import Params
from .hopper import HopperFamily
from .points import Branch

def result(family: HopperFamily, br: Branch, lo: float, hi: float) -> dict:
    """The branch as one JSON-able object."""
    return dict(engine=family.engine_name, param=family.param, kind=family.kind, range=[lo, hi],
                ds=family.ds if family.kind != "ds" else None, nominal=family.nominal,
                params=family.base.as_dict(), **br.as_dict())


def _ev_text(eigenvalues) -> str:
    return "  ".join(f"{z.real:9.5f}" + (f"{z.imag:+.4f}j" if abs(z.imag) > 1e-12 else "")
                     for z in eigenvalues)


def table(family: HopperFamily, br: Branch, every: bool = False) -> str:
    """The special points, then the marked points (every point with `every`)."""
    name = "Delta s" if family.kind == "ds" else family.param
    lines = [f"engine {family.engine_name}: branch in {name} over [{br.points[0].lam:g}, "
             f"{br.points[-1].lam:g}], {len(br.points)} points, {br.evaluations} strides; ends: "
             f"{br.ends[0]}; {br.ends[1]}"]
    if br.special:
        lines.append("special points:")
        for sp in br.special:
            z = sp.value
            val = f"{z.real:.6g}" + (f"{z.imag:+.6g}j" if abs(z.imag) > 1e-12 else "")
            what = "det(ctrb)" if sp.kind == "controllability" else "eigenvalue"
            lines.append(f"  {sp.kind:<16} {name} = {sp.point.lam:.9g} (bracket {sp.bracket:.1g}), "
                         f"{what} {val}; x = {np.round(sp.point.x, 6).tolist()}"
                         + (f"  [{sp.note}]" if sp.note else ""))
    else:
        lines.append("special points: none")
    rows = br.points if every else [br.points[0]] + [p for p in br.marks() if p is not br.points[0]
                                                    and p is not br.points[-1]] + [br.points[-1]]
    if not every:   # a range's end that is also where the branch started is one row, not two
        rows = [p for i, p in enumerate(rows) if not any(q.lam == p.lam for q in rows[:i])]
    lines.append(f"{name:>12} {'theta':>9} {'ldot':>9} {'thetadot':>9} {'rho':>8} rank  eigenvalues")
    for p in rows:
        rank = "-" if p.controllability_rank is None else str(p.controllability_rank)
        lines.append(f"{p.lam:12.6g} {p.x[0]:9.5f} {p.x[1]:9.5f} {p.x[2]:9.5f} {p.spectral_radius:8.4f} "
                     f"{rank:>4}  {_ev_text(p.eigenvalues)}" + ("  *" if p.mark and every else ""))
    return "\n".join(lines)


def write_png(path: str, family: HopperFamily, branches: dict[str, Branch]) -> None:
    """State components and |lambda_i| along each engine's branch; Table 2.3's points for
    the nominal hopper's Delta s branch; special points circled."""
    from ..figures import _plt, STYLE
    plt = _plt()
    fig, axes = plt.subplots(2, 2, figsize=(10, 7), sharex=True)
    name = r"$\Delta s$ (m)" if family.kind == "ds" else family.param
    labels = (r"$\theta$ (rad)", r"$\dot{l}$ (m/s)", r"$\dot{\theta}$ (rad/s)")
    for engine, br in branches.items():
        lam = np.array([p.lam for p in br.points])
        X = np.array([p.x for p in br.points])
        E = np.array([np.abs(p.eigenvalues) for p in br.points])
        style = STYLE.get(engine, {})
        for i, ax in enumerate(axes.flat[:3]):
            ax.plot(lam, X[:, i], label=engine, **style)
        for j in range(E.shape[1]):
            axes[1, 1].plot(lam, E[:, j], color=f"C{j}", **style)
        for sp in br.special:
            y = max(abs(sp.value), 1e-3) if sp.kind != "controllability" else 1.0
            axes[1, 1].plot(sp.point.lam, y, "o", mfc="none", color="k")
            axes[1, 1].annotate(sp.kind.replace("_", " "), (sp.point.lam, y), fontsize=7,
                                xytext=(4, 4), textcoords="offset points")
    if family.kind == "ds" and family.base == Params():
        ds = sorted(thesis.FIXED_POINTS)
        T = np.array([thesis.FIXED_POINTS[d] for d in ds])
        for i, ax in enumerate(axes.flat[:3]):
            ax.plot(ds, T[:, i], "kx", ms=5, label="thesis Table 2.3")
        ev = np.array([sorted(np.abs(thesis.EIGENVALUES[d]), reverse=True) for d in ds])
        axes[1, 1].plot(ds, ev, "kx", ms=5)
    for i, ax in enumerate(axes.flat[:3]):
        ax.set_ylabel(labels[i])
    axes[1, 1].set_yscale("log")
    axes[1, 1].axhline(1.0, color="0.5", lw=0.8)
    axes[1, 1].set_ylabel(r"$|\lambda_i|$ of A")
    for ax in axes[1]:
        ax.set_xlabel(name)
    axes[0, 0].legend(fontsize=8)
    fig.suptitle("fixed-point branch in " + ("Delta s" if family.kind == "ds" else family.param)
                 + f", {', '.join(branches)} engine" + ("s" if len(branches) > 1 else ""))
    fig.tight_layout()
    save_figure(fig, path, dpi=120)   # the name as given: no suffix added
    plt.close(fig)
