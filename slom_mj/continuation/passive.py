"""Is the passive gait ever open-loop stable?  The chapter 2 gait (Delta s with tau = 0),
continued over the parameters the thesis varies -- Delta s, and the offset d, whose value 0
is the in-place hopper of section 2.3 -- and over each other mass, inertia, length and
stiffness of Table 2.1 (0.5 to 2 times nominal, or to 1 % inside the rule that stops
it first).  Each branch reports the smallest spectral
radius of A along it and where; a gait is stable where that is below 1.

The study runs on the capped schedule (`Params.capped()`, phase 2 at most 0.7 T_est) unless
its hopper has a cap of its own: its Delta s branches go down to 0.005 m and its d branch
holds Delta s = 0.01 m, hops too short for the thesis's fixed T_a (see `schedule.CAPPED_ROWS`;
at Delta s = 0.05 m the two schedules are the same gait)."""
from __future__ import annotations

from .. import thesis
from ..params import ParameterError, Params
from .hopper import branch

DS_VALUES = (0.01, 0.05, 0.1, 0.15)
D_VALUES = (0.0, 0.05, 0.1, 0.2)
D_RANGE = (0.0, 0.3)
FIELDS = ("m_b", "m_l", "I_b", "I_l", "h", "K_s", "L_L")
SPAN = (0.5, 2.0)


def plan(base: Params) -> list[tuple[str, str, float, float, dict]]:
    """(label, parameter, low, high, the hopper held) of every branch of the study."""
    out = []
    for d in D_VALUES:
        label = "Delta s, in place (d = 0)" if d == 0 else f"Delta s at d = {d:g} m"
        out.append((label, "ds", 0.005, 0.2, dict(d=d)))
    for ds in DS_VALUES:
        out.append((f"d at Delta s = {ds:g} m", "d", *D_RANGE, dict(ds=ds)))
    for name in FIELDS:
        v = getattr(base, name)
        lo, hi = (_inside(base, name, v, k * v) for k in SPAN)
        out.append((f"{name} at Delta s = {thesis.NOMINAL_DS:g} m", name, lo, hi, {}))
    return out


def _inside(base: Params, name: str, v: float, end: float) -> float:
    """`end`, or where the field's rules stop it on the way from v (h < L_L, ...): 1 % inside."""
    def ok(value):
        try:
            base.replace(**{name: value})
            return True
        except ParameterError:
            return False
    if ok(end):
        return end
    good, bad = v, end
    for _ in range(60):
        mid = 0.5 * (good + bad)
        good, bad = (mid, bad) if ok(mid) else (good, mid)
    return v + 0.99 * (good - v)


def study(engine: str = "reference", base: Params | None = None, progress: bool = False) -> list[dict]:
    """One row per branch of `plan`: its ends, the smallest spectral radius along it and
    where, the stable fraction of its points, and its special points.  `progress`: a bar of
    the branches followed, against their number, on standard error (the tool's)."""
    from ..progress import Progress
    base = base or Params()
    if base.T_a_max_fraction == float("inf"):
        base = base.capped()
    rows = []
    branches = plan(base)
    bar = Progress(progress, f"branches on {engine}", "branch", total=len(branches))
    for label, param, lo, hi, held in branches:
        params = base.replace(d=held["d"]) if "d" in held else base
        # the bar moves by whole branches (a first MuJoCo branch takes 15 s): its note says
        # how far along its range the branch in hand is
        told = (lambda share, label=label: bar.note(f"{label}: {share}% of its range")) if progress else False
        _, br = branch(engine, param, lo, hi, base=params, ds=held.get("ds", thesis.NOMINAL_DS), marks=[],
                       progress=told)
        best = min(br.points, key=lambda p: p.spectral_radius)
        rows.append(dict(branch=label, param=param, range=[br.points[0].lam, br.points[-1].lam],
                         points=len(br.points), min_spectral_radius=best.spectral_radius, at=best.lam,
                         x_at=best.x.tolist(), stable_fraction=sum(p.stable for p in br.points) / len(br.points),
                         special=[f"{sp.kind} at {sp.point.lam:.6g}" for sp in br.special], ends=list(br.ends)))
        bar.tick()
    bar.close()
    return rows


def study_table(rows: list[dict]) -> str:
    lines = [f"{'branch':<28} {'range':>19} {'min rho':>8} {'at':>9} {'stable':>7}  special points"]
    for r in rows:
        lo, hi = r["range"]
        lines.append(f"{r['branch']:<28} {lo:9.4g}:{hi:<9.4g} {r['min_spectral_radius']:8.4f} {r['at']:9.4g} "
                     f"{100 * r['stable_fraction']:6.1f}%  {'; '.join(r['special']) or '-'}")
    stable = [r for r in rows if r["stable_fraction"] > 0]
    lines.append("open-loop stable gaits: " + ("none on any branch (the smallest spectral radius is "
                 f"{min(r['min_spectral_radius'] for r in rows):.4f})" if not stable else
                 "; ".join(f"{r['branch']}" for r in stable)))
    return "\n".join(lines)
