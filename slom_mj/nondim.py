"""Non-dimensional groups of the hopper (thesis recommendation 6.2.7), and back.

The thesis suggests m_b/m_l, d/h, (I_b + I_l)/(m_l d^2), m_l g/(K_s d) and L_0 h/d.  The
last of these has the dimension of a length (m), so it cannot be a group; this module uses
L_0/h in its place, the ratio of the leg's free length to its centre-of-mass height, which
is what the other groups leave free.  Two more groups fix the rest of the dynamics:

    mass_ratio          m_b / m_l
    offset_ratio        d / h
    inertia_ratio       (I_b + I_l) / (m_l d^2)        (d > 0)
    gravity_stiffness   m_l g / (K_s d)                (d > 0)
    length_ratio        L_0 / h
    leg_inertia_ratio   I_l / (m_l h^2)
    precompression      delta / L_0

`groups(p)` computes them; `from_groups(values, base)` gives the `Params` family member
with those groups, holding base's scales: m_l, d and g (the mass, length and
acceleration units), and base's split of L_0 into L_LB + delta + L_L with L_LB held.
`from_groups(groups(p), p)` gives p back, to rounding.
"""
from __future__ import annotations

import math

from .params import ParameterError, Params, check_params

GROUPS = {
    "mass_ratio": "m_b / m_l",
    "offset_ratio": "d / h",
    "inertia_ratio": "(I_b + I_l) / (m_l d^2)",
    "gravity_stiffness": "m_l g / (K_s d)",
    "length_ratio": "L_0 / h",
    "leg_inertia_ratio": "I_l / (m_l h^2)",
    "precompression": "delta / L_0",
}
# the names the thesis's own notation suggests, accepted as aliases
ALIASES = {
    "m_b_over_m_l": "mass_ratio",
    "d_over_h": "offset_ratio",
    "I_b_I_l_over_m_l_d2": "inertia_ratio",
    "m_l_g_over_K_s_d": "gravity_stiffness",
    "L_0_over_h": "length_ratio",
}
THESIS_GROUPS = ("mass_ratio", "offset_ratio", "inertia_ratio", "gravity_stiffness", "length_ratio")


def canonical(name: str) -> str:
    """The group's name, from its name or its alias; one error listing them otherwise."""
    name = ALIASES.get(name, name)
    if name not in GROUPS:
        known = ", ".join(list(GROUPS) + list(ALIASES))
        raise ParameterError(f"unknown non-dimensional group {name!r}; known: {known}")
    return name


def groups(p: Params) -> dict[str, float]:
    """Every group of `p` (inertia_ratio and gravity_stiffness need d > 0)."""
    if not p.d > 0:
        raise ParameterError(f"parameter d={p.d!r}: the groups divide by the offset d, which must be > 0 "
                             "(the in-place hopper, d = 0, has no offset to scale by)")
    return dict(mass_ratio=p.m_b / p.m_l, offset_ratio=p.d / p.h,
                inertia_ratio=(p.I_b + p.I_l) / (p.m_l * p.d ** 2),
                gravity_stiffness=p.m_l * p.g / (p.K_s * p.d), length_ratio=p.L_0 / p.h,
                leg_inertia_ratio=p.I_l / (p.m_l * p.h ** 2), precompression=p.delta / p.L_0)


def from_groups(values: dict[str, float], base: Params | None = None) -> Params:
    """The `Params` with the given groups (the others as in `base`), holding base's m_l, d,
    g and L_LB.  A set of groups no hopper has (a negative I_b, a leg shorter than its
    stop) raises ParameterError naming the group."""
    check_params(base, "base")
    if not isinstance(values, dict):
        raise ParameterError(f"values={values!r}: give a dict of group values, e.g. {{'kappa': 1.2}}")
    base = base or Params()
    g = groups(base)
    for name, v in values.items():
        name = canonical(name)
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or not v > 0:
            raise ParameterError(f"group {name}={v!r}: must be a positive number ({GROUPS[name]})")
        g[name] = float(v)
    m_l, d, grav = base.m_l, base.d, base.g
    h = d / g["offset_ratio"]
    I_l = g["leg_inertia_ratio"] * m_l * h ** 2
    I_b = g["inertia_ratio"] * m_l * d ** 2 - I_l
    if not I_b > 0:
        raise ParameterError(f"group inertia_ratio={g['inertia_ratio']!r} gives I_b={I_b!r} kg m^2 "
                             f"(it must exceed the leg's share I_l/(m_l d^2) = {I_l / (m_l * d * d)!r})")
    L_0 = g["length_ratio"] * h
    delta = g["precompression"] * L_0
    L_L = L_0 - base.L_LB - delta
    if not L_L > 0:
        raise ParameterError(f"group length_ratio={g['length_ratio']!r} gives L_L={L_L!r} m: the leg "
                             f"would be shorter than L_LB + delta")
    return base.replace(m_b=g["mass_ratio"] * m_l, h=h, I_b=I_b, I_l=I_l,
                        K_s=m_l * grav / (g["gravity_stiffness"] * d), delta=delta, L_L=L_L)


def describe(p: Params) -> list[tuple[str, str, float]]:
    """(name, formula, value) of every group of `p`, the thesis's five first."""
    g = groups(p)
    return [(n, GROUPS[n], g[n]) for n in GROUPS]
