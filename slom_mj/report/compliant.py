"""The report's section "rigid and compliant": the two MuJoCo engines side by side.

`mujoco` is MuJoCo integrating the rigid-body dynamics with the rigid impact law and the
pinned foot; `mujoco-contact` is MuJoCo's own contact, stop and latch.  Per quantity of
every other table, the two values and their difference; and one stride's error against the
reference at rtol 1e-12, against the timestep, for both (a figure)."""
from __future__ import annotations

import os

import numpy as np

from ..outputs import save_figure
from .rows import Section, Table

RIGID, COMPLIANT = "mujoco", "mujoco-contact"
TIMESTEPS = (1e-3, 5e-4, 2.5e-4, 1.25e-4)    # s: the convergence figure's timesteps
CASES = ((0.05, 0.0), (0.05, -0.5), (0.15, 0.0))   # (Delta s, landing height): from the fixed point


def stride_errors(timesteps=TIMESTEPS, cases=CASES) -> dict:
    """{engine: {case label: [largest |x - x_ref| of one stride at each timestep]}} from the
    reference engine's fixed point at each Delta s, the reference at rtol = atol = 1e-12."""
    from ..analysis import nominal_fixed_point
    from ..engines import make_engine
    from ..stride import Inputs, State
    ref = make_engine("reference", rtol=1e-12, atol=1e-12)
    out: dict = {RIGID: {}, COMPLIANT: {}}
    for ds, H in cases:
        _, fp = nominal_fixed_point("reference", ds=ds)
        s = State.from_vector(fp.x)
        x_ref = ref.stride(s, Inputs(ds), landing_height=H).state.x
        label = f"Delta s = {ds:g} m, H = {H:g} m"
        for eng in (RIGID, COMPLIANT):
            errs = []
            for dt in timesteps:
                res = make_engine(eng, timestep=dt).stride(s, Inputs(ds), landing_height=H)
                errs.append(float(np.max(np.abs(res.state.x - x_ref))) if res.ok else float("nan"))
            out[eng][label] = errs
    return out


def fitted_order(timesteps, errors) -> float:
    """The slope of log(error) against log(timestep), least squares."""
    t, e = np.log(np.asarray(timesteps)), np.log(np.asarray(errors))
    return float(np.polyfit(t, e, 1)[0])


def _figure(errors: dict, timesteps, path: str) -> None:
    from ..figures import _plt
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    for eng, style in ((RIGID, "-o"), (COMPLIANT, "--s")):
        for label, errs in errors[eng].items():
            ax.loglog(np.array(timesteps) * 1e3, errs, style, label=f"{eng}: {label}")
    ax.set_xlabel("timestep (ms)")
    ax.set_ylabel("one stride: largest |x - x_reference|")
    ax.set_title("Stride error against the timestep")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    save_figure(fig, path, dpi=110)
    plt.close(fig)


def table_label(caption: str) -> str:
    """A table's short name for the rows it lends: the caption's head ("Table 2.3"), and its
    criterion where it has one (the basin tables come once per criterion, with the same rows)."""
    head = caption.split(":")[0]
    if "criterion " in caption:
        head += ", criterion " + caption.split("criterion ")[1].split(" ")[0]
    return head


def section(sections: list[Section], out: str, quick: bool) -> Section | None:
    """The section, from the other sections' tables (None unless both MuJoCo engines ran)."""
    sec = Section("compliant", "Rigid and compliant: the two MuJoCo engines")
    t = Table(f"Every quantity on both MuJoCo engines: {RIGID} (rigid impacts, pinned foot) and {COMPLIANT} "
              "(MuJoCo's contact), and the difference compliant - rigid", [RIGID, COMPLIANT, "difference"])
    largest: dict[str, float] = {}
    for s in sections:
        for table in s.tables:
            if RIGID not in table.columns or COMPLIANT not in table.columns:
                continue
            for r in table.rows:
                a, b = (r["cells"].get(c, {}).get("value") for c in (RIGID, COMPLIANT))
                if a is None or b is None:
                    continue
                key = table_label(table.caption)
                t.add(f"{key}: {r['item']}", None, {RIGID: a, COMPLIANT: b, "difference": b - a}, {})
                rel = abs(b - a) / max(abs(a), 1e-12)
                largest[key] = max(largest.get(key, 0.0), rel)
    if not t.rows:
        return None
    timesteps = TIMESTEPS[:3] if quick else TIMESTEPS
    cases = CASES[:1] if quick else CASES
    errors = stride_errors(timesteps, cases)
    conv = Table("One stride from the reference's fixed point against the reference (rtol 1e-12): the largest "
                 "state error at each timestep, and the fitted order", [RIGID, COMPLIANT])
    for label in errors[RIGID]:
        for k, dt in enumerate(timesteps):
            conv.add(f"{label}, timestep {dt * 1e3:g} ms", None,
                     {e: errors[e][label][k] for e in (RIGID, COMPLIANT)}, {})
        conv.add(f"{label}, fitted order", None,
                 {e: fitted_order(timesteps, errors[e][label]) for e in (RIGID, COMPLIANT)}, {})
    folder = os.path.join(out, "figures")
    os.makedirs(folder, exist_ok=True)
    _figure(errors, timesteps, os.path.join(folder, "stride_error_timestep.png"))
    sec.figures.append(("figures/stride_error_timestep.png",
                        "One stride's error against the timestep: the rigid MuJoCo engine is second order, "
                        "MuJoCo's contact first order"))
    sec.tables = [t, conv]
    sec.text = ("The largest relative difference between the two MuJoCo engines, per table: "
                + "; ".join(f"{k} {v:.2g}" for k, v in largest.items()) + ".  The compliant engine's "
                "contact is soft (a time constant of two timesteps), its friction acts on velocities, and "
                "its impacts take two or three steps: its stride is first order in the timestep.")
    return sec
