"""Continuation: special points on maps with known bifurcations, the gait's branch against
Tables 2.3 and 2.7 on both engines, the non-dimensional map, and the CLI's one-line errors."""
import json
import math
import subprocess
import sys

import numpy as np
import pytest

from slom_mj import nondim, thesis
from slom_mj.continuation import Problem, branch, follow
from slom_mj.params import ParameterError, Params
from slom_mj.tolerances import TOL


class Fold(Problem):
    """x1' = x1 + lam - x1^2: fixed points x1 = +-sqrt(lam), a fold at lam = 0 with the
    eigenvalue 1 - 2 x1 = 1; x1 = 1/2 (lam = 1/4) has the eigenvalue 0."""
    dx = np.full(3, 1e-4)
    tol = 1e-12

    def map(self, x, lam):
        return np.array([x[0] + lam - x[0] ** 2, 0.5 * x[1] + x[0], -0.3 * x[2] + 0.1])

    def dlam(self, lam):
        return 1e-4


def test_fold_found_to_1e_6_and_followed_around():
    br = follow(Fold(), [0.7, 1.4, 0.08], 0.5, -1.0, 0.8)
    folds = [sp for sp in br.special if sp.kind == "fold"]
    assert len(folds) == 1
    assert abs(folds[0].point.lam) < 1e-6 and abs(folds[0].value - 1.0) < 1e-6
    assert abs(folds[0].point.x[0]) < 1e-3          # x1 ~ sqrt(error in lam)
    # both ends reach lam = 0.8: one on each side of the fold
    ends = (br.points[0], br.points[-1])
    assert all(abs(p.lam - 0.8) < 1e-12 for p in ends)
    assert sorted(p.x[0] for p in ends) == pytest.approx([-math.sqrt(0.8), math.sqrt(0.8)], abs=1e-9)
    zero = [sp for sp in br.special if sp.kind == "zero_eigenvalue"]
    assert len(zero) == 1 and abs(zero[0].point.lam - 0.25) < 1e-6
    # the stable upper half, the unstable lower half
    assert all(p.stable == (p.x[0] > 0) for p in br.points if abs(p.x[0]) > 1e-3)


class Linear(Problem):
    """A fixed point at 0 whose eigenvalues move with lam: a real one, -lam (crosses -1 at
    lam = 1); a complex pair, 0.9 (1 + lam) e^{+-i} (crosses the unit circle at lam = 1/0.9
    - 1); and a control column b that loses the first mode when lam = 0.3."""
    dx = np.full(3, 1e-3)
    tol = 1e-12

    def A(self, lam):
        r = 0.9 * (1 + lam)
        c, s = math.cos(1.0), math.sin(1.0)
        return np.array([[-lam, 0, 0], [0, r * c, -r * s], [0, r * s, r * c]])

    def map(self, x, lam):
        return self.A(lam) @ x

    def dlam(self, lam):
        return 1e-4

    def control(self, x, lam):
        return np.array([lam - 0.3, 1.0, 0.0])


def test_period_doubling_neimark_sacker_and_controllability_on_a_known_map():
    br = follow(Linear(), [0.0, 0.0, 0.0], 0.5, 0.0, 1.5)
    found = {sp.kind: sp for sp in br.special}
    assert abs(found["period_doubling"].point.lam - 1.0) < 1e-6
    assert abs(found["period_doubling"].value + 1.0) < 1e-6
    assert abs(found["neimark_sacker"].point.lam - (1 / 0.9 - 1)) < 1e-6
    assert abs(abs(found["neimark_sacker"].value) - 1.0) < 1e-6
    assert abs(found["controllability"].point.lam - 0.3) < 1e-6
    assert "fold" not in found


def test_bad_ranges_and_starts_say_so():
    from slom_mj.continuation import BranchError
    with pytest.raises(BranchError, match="low < high"):
        follow(Fold(), [0.7, 1.4, 0.08], 0.5, 1.0, 1.0)
    with pytest.raises(BranchError, match="outside the range"):
        follow(Fold(), [0.7, 1.4, 0.08], 2.0, 0.0, 1.0)
    with pytest.raises(BranchError, match="no fixed point at the start"):
        follow(Fold(), [0.7, 1.4, 0.08], -0.5, -1.0, 1.0)   # lam < 0: no fixed point


@pytest.fixture(scope="module")
def ds_branch():
    """The Delta s branch on the capped schedule, which reaches the shortest hops."""
    return branch("reference", base=Params().capped())[1]


def _lands_on_the_tables(br, rows):
    marks = {round(p.lam, 6): p for p in br.marks()}
    assert sorted(marks) == rows
    for ds, p in marks.items():
        assert p.residual < 1e-10
        assert TOL["fixed_points"]["reference"].ok(p.x, thesis.FIXED_POINTS[ds]), (ds, p.x)
        assert TOL["open_loop_eigenvalues"]["reference"].ok(np.sort(p.eigenvalues.real), np.sort(thesis.EIGENVALUES[ds]))
    assert not any(p.stable for p in br.points)      # Table 2.7: unstable everywhere


def test_ds_branch_reproduces_tables_2_3_and_2_7(ds_branch):
    """On the capped schedule the branch runs from 0.005 to 0.2 m and lands on all 15 rows
    of Table 2.3 within the fixed-point tests' tolerance; its eigenvalues meet Table 2.7's."""
    _lands_on_the_tables(ds_branch, sorted(thesis.FIXED_POINTS))
    assert ds_branch.points[0].lam == pytest.approx(0.005) and ds_branch.points[-1].lam == pytest.approx(0.2)


def test_ds_branch_on_the_thesis_schedule_ends_where_the_hop_is_too_short():
    """On the thesis's schedule (phase 2 lasts T_a on every hop) the branch lands on the rows
    0.03-0.15 m and ends below 0.03 m, at the Delta s where the foot is back on the ground
    before phase 2 ends: the reason `schedule.CAPPED_ROWS` holds 0.01 and 0.02 m."""
    br = branch("reference")[1]
    _lands_on_the_tables(br, [d for d in sorted(thesis.FIXED_POINTS) if d >= 0.03])
    assert 0.02 < br.points[0].lam < 0.03 and br.points[-1].lam == pytest.approx(0.2)
    assert "foot_hit_ground" in br.ends[0] and "flight phase 2" in br.ends[0]


def thesis_zero_crossing() -> float:
    """Where lambda_2 of Table 2.7 crosses 0: the root between 0.04 and 0.05 of the cubic
    through the rows 0.03-0.06."""
    ds = [0.03, 0.04, 0.05, 0.06]
    roots = np.roots(np.polyfit(ds, [thesis.EIGENVALUES[d][1] for d in ds], 3))
    return float(next(r.real for r in roots if abs(r.imag) < 1e-12 and 0.04 < r.real < 0.05))


# Table 2.7's eigenvalue tolerance (5e-4 absolute near 0) over the slope of lambda_2 there
# (-9.8 per metre) is 5e-5 m of Delta s.
ZERO_CROSSING_TOL = 5e-5


def test_lambda_2_crosses_zero_where_table_2_7_says(ds_branch):
    zero = [sp for sp in ds_branch.special if sp.kind == "zero_eigenvalue"]
    assert len(zero) == 1
    assert abs(zero[0].value) < 1e-8 and zero[0].bracket < 1e-9
    assert abs(zero[0].point.lam - thesis_zero_crossing()) < ZERO_CROSSING_TOL


def test_mujoco_branch_through_the_zero_crossing(ds_branch):
    """MuJoCo over 0.04-0.06 m: its Table 2.3 rows within MuJoCo's fixed-point tolerance,
    and its zero crossing within the same 5e-5 m of the thesis's."""
    _, br = branch("mujoco", "ds", 0.04, 0.06)
    for p in br.marks():
        assert TOL["fixed_points"]["mujoco"].ok(p.x, thesis.FIXED_POINTS[round(p.lam, 6)])
    zero = [sp for sp in br.special if sp.kind == "zero_eigenvalue"]
    assert len(zero) == 1 and abs(zero[0].point.lam - thesis_zero_crossing()) < ZERO_CROSSING_TOL


def test_field_branch_starts_from_the_nominal_hopper_outside_its_range():
    fam, br = branch("reference", "K_s", 2500, 3000)
    assert br.points[0].lam == pytest.approx(2500) and br.points[-1].lam == pytest.approx(3000)
    assert all(2500 - 1e-9 <= p.lam <= 3000 + 1e-9 for p in br.points)
    assert all(p.residual < 1e-10 for p in br.points)


def test_a_mu_branch_of_the_no_slip_hopper_starts_at_its_ranges_upper_end():
    """mu is inf on the thesis's hopper, so a branch in mu needs its range's ends (its
    default range around inf was refused even where both ends were given) and starts at the
    upper end: there its point is the fixed point at that mu, solved on its own."""
    from slom_mj import ReturnMap, fixed_point, make_engine, nominal_fixed_point
    fam, br = branch("reference", "mu", 0.5, 1.0)
    assert br.points[0].lam == pytest.approx(0.5) and br.points[-1].lam == pytest.approx(1.0)
    assert all(p.residual < 1e-10 for p in br.points)
    rmap = ReturnMap(make_engine("reference", Params(mu=1.0)))
    direct = fixed_point(rmap, [0.05], nominal_fixed_point("reference")[1].x)
    end = min(br.points, key=lambda p: abs(p.lam - 1.0))
    np.testing.assert_allclose(end.x, direct.x, rtol=0, atol=1e-9)


def test_group_walk_holds_the_other_groups():
    fam, br = branch("reference", "gravity_stiffness", 0.01, 0.02)
    g0 = nondim.groups(Params())
    for p in br.points[:: max(1, len(br.points) // 5)]:
        g = nondim.groups(fam.params_at(p.lam))
        assert g["gravity_stiffness"] == pytest.approx(p.lam, rel=1e-12)
        for name, v in g0.items():
            if name != "gravity_stiffness":
                assert g[name] == pytest.approx(v, rel=1e-12)


@pytest.mark.parametrize("seed", range(5))
def test_nondimensional_map_inverts_exactly(seed):
    rng = np.random.default_rng(seed)
    base = Params()
    p = base.replace(m_b=base.m_b * rng.uniform(0.6, 1.6), I_b=base.I_b * rng.uniform(0.6, 1.6),
                     h=base.h * rng.uniform(0.8, 1.2), K_s=base.K_s * rng.uniform(0.5, 2),
                     L_L=base.L_L * rng.uniform(0.9, 1.3), I_l=base.I_l * rng.uniform(0.5, 2))
    back = nondim.from_groups(nondim.groups(p), p)
    for name, v in p.as_dict().items():
        if name != "torque_profile":
            assert getattr(back, name) == pytest.approx(v, rel=1e-14, abs=0), name
    # and the other way: groups of a family member are the groups asked for
    want = {k: v * rng.uniform(0.8, 1.2) for k, v in nondim.groups(p).items()}
    got = nondim.groups(nondim.from_groups(want, p))
    for k in want:
        assert got[k] == pytest.approx(want[k], rel=1e-14), k


def test_nondimensional_errors():
    with pytest.raises(ParameterError, match="unknown non-dimensional group 'nope'"):
        nondim.canonical("nope")
    with pytest.raises(ParameterError, match="offset d"):
        nondim.groups(Params(d=0.0))
    with pytest.raises(ParameterError, match="I_b="):
        nondim.from_groups({"inertia_ratio": 1.0})
    assert nondim.canonical("m_l_g_over_K_s_d") == "gravity_stiffness"


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "slom_mj.continuation", *args],
                          capture_output=True, text=True, timeout=300)


@pytest.mark.parametrize("args, words", [
    (["--param", "nope"], "unknown parameter 'nope'"),
    (["--group", "nope"], "unknown parameter 'nope'"),
    (["--param", "K_s", "--range", "3000:1000"], "is empty"),
    (["--param", "K_s", "--range", "1000"], "expected LOW:HIGH"),
    (["--param", "h", "--range", "0.2:0.6"], "h < L_L"),
    (["--param", "d", "--range", "-0.1:0.1"], "d >= 0"),
    (["--range", "0:0.3"], "spring cavity"),
    (["--param", "torque_profile"], "not a number"),
    (["--param", "K_s", "--range", "1000:inf"], "both ends must be finite numbers"),
    (["--param", "ds_quantum"], "rounds the applied Delta s to a grid"),
    (["--param", "tau_quantum"], "rounds the applied torque to a grid"),
])
def test_cli_bad_input_is_one_line(args, words):
    out = _cli(*args)
    assert out.returncode == 2, out
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and words in lines[0], out.stderr


def test_cli_json_and_png(tmp_path):
    png = tmp_path / "b.png"
    out = _cli("--param", "K_s", "--range", "1800:2200", "--json", "--png", str(png))
    assert out.returncode == 0, out.stderr
    res = json.loads(out.stdout)
    assert res["param"] == "K_s" and res["points"] and png.stat().st_size > 10_000
    assert any(p["mark"] and p["lam"] == 2000.0 for p in res["points"])


def test_the_passive_study_runs_on_the_capped_schedule_and_finds_no_stable_gait():
    """`--passive` (its own --help's example) failed on the thesis's schedule: its branches
    reach Delta s = 0.005 m, and its d branch holds 0.01 m, hops too short for phase 1 + T_a.
    It runs on the capped schedule, every branch to its ends, and finds the thesis's answer
    (Table 2.7: unstable everywhere)."""
    from slom_mj.continuation.passive import plan, study
    rows = study("reference")
    assert len(rows) == len(plan(Params().capped()))
    assert all(r["stable_fraction"] == 0 and r["min_spectral_radius"] > 1 for r in rows)
    ds_rows = [r for r in rows if r["param"] == "ds"]
    assert all(r["range"][0] == pytest.approx(0.005) and r["range"][1] == pytest.approx(0.2) for r in ds_rows)


def test_a_single_branch_shows_its_progress_with_a_total():
    """The tool once said nothing while it followed one branch (100 s on mujoco-contact): a bar
    of the share of the range covered, out of 100, on standard error; none with --json."""
    r = subprocess.run([sys.executable, "-m", "slom_mj.continuation", "--range", "0.05:0.1"], capture_output=True,
                       text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    bars = [x for x in r.stderr.replace("\r", "\n").splitlines() if x.startswith("ds on reference:")]
    assert bars and bars[-1].split("|")[-1].strip().startswith("100/100"), r.stderr
    r = subprocess.run([sys.executable, "-m", "slom_mj.continuation", "--range", "0.05:0.1", "--json"],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0 and "ds on reference" not in r.stderr
