"""The library as a notebook uses it: renders that never touch the process, replay in the
viewer, results as tables, self-explaining output, packaging, the model files."""
import json
import os
import re
import shutil
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

import slom_mj
from slom_mj import basin

ROOT = Path(__file__).resolve().parent.parent
BIN = Path(sys.executable).parent


def _python(code: str, env=None, timeout=300, cwd=None):
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=timeout,
                          env=dict(os.environ, **(env or {})), cwd=cwd)


def test_render_with_a_broken_gl_raises_one_exception_and_leaves_the_process_alone(tmp_path):
    """EGL cannot start: the library raises RenderError naming MUJOCO_GL; it does not re-run
    or replace the process (a Jupyter kernel's arguments stay its own)."""
    code = """
import os, sys
pid, argv = os.getpid(), list(sys.argv)
from slom_mj import nominal_fixed_point, open_loop
from slom_mj.render import RenderError, render
rmap, fp = nominal_fixed_point("reference")
seq = open_loop(rmap, fp.x, fp.u, 1)
try:
    render(seq, 64, 48)
except RenderError as exc:
    print("RenderError:", exc)
print(os.getpid() == pid, sys.argv == argv)
"""
    env = dict(MUJOCO_GL="egl", __EGL_VENDOR_LIBRARY_FILENAMES=str(tmp_path / "none.json"))
    r = subprocess.run([sys.executable, "-c", code, "-f", "kernel.json"], capture_output=True, text=True,
                       timeout=300, env=dict(os.environ, **env))
    assert r.returncode == 0, r.stderr
    lines = r.stdout.strip().splitlines()
    assert lines[-1] == "True True"
    assert lines[0].startswith("RenderError:") and "MUJOCO_GL='egl'" in lines[0]


def test_render_of_a_closed_loop_and_of_a_trajectory(tmp_path):
    code = f"""
import os
os.environ["MUJOCO_GL"] = "egl"
import mediapy, numpy as np
from slom_mj import nominal_fixed_point, run, Terrain
from slom_mj.controllers import build
from slom_mj import render
rmap, fp = nominal_fixed_point("reference")
res = run(rmap, build("lqr"), fp.x, Terrain("DAN", -0.03), max_hops=3, trajectory=True, until_converged=False)
a = render.render(res, 96, 72, fps=8)
b = render.render(res.trajectory(), 96, 72, fps=8)
mediapy.write_video({str(tmp_path / 'plain.mp4')!r}, a, fps=8)      # plain mediapy works too
print(len(a), len(b), *a[0].shape, a[0].dtype)
"""
    r = _python(code)
    assert r.returncode == 0, r.stderr
    n_a, n_b, h, w, c, dtype = r.stdout.split()
    assert int(n_a) == int(n_b) > 10 and (h, w, c, dtype) == ("72", "96", "3", "uint8")
    assert (tmp_path / "plain.mp4").stat().st_size > 1000


def test_viewer_replay_under_xvfb():
    xvfb = shutil.which("xvfb-run")
    assert xvfb, "setup.sh installs xvfb (Debian's xvfb) for this test"
    r = subprocess.run([xvfb, "-a", "-s", "-screen 0 800x600x24", sys.executable, "-m", "slom_mj.view",
                        "--hops", "1", "--frames", "25", "--speed", "4"], capture_output=True, text=True,
                       timeout=300, env=dict(os.environ, MUJOCO_GL="glfw"))
    assert r.returncode == 0, r.stderr
    assert "replayed 25 frames" in r.stdout


def test_example_runs_and_writes_its_figures(tmp_path):
    r = subprocess.run([sys.executable, str(ROOT / "examples" / "quickstart.py"), str(tmp_path)],
                       capture_output=True, text=True, timeout=600, env=dict(os.environ, MUJOCO_GL="egl"))
    assert r.returncode == 0, r.stderr
    assert "converged" in r.stdout
    assert (tmp_path / "closed_loop.png").read_bytes()[:4] == b"\x89PNG"
    assert (tmp_path / "hops.gif").read_bytes()[:3] == b"GIF"


def test_example_runs_as_a_notebook_in_a_fresh_kernel(tmp_path):
    """The quickstart as a notebook (jupytext), executed in a fresh kernel (nbclient) from an
    empty folder: every cell runs, the plot and the video show inline, and the files go to
    the folder QUICKSTART_OUT names, nothing anywhere else."""
    import jupytext
    import nbclient
    nb = jupytext.read(ROOT / "examples" / "quickstart.py")
    work, out = tmp_path / "cwd", tmp_path / "mine"
    work.mkdir()
    env = dict(os.environ, MUJOCO_GL="egl", QUICKSTART_OUT=str(out))
    old = dict(os.environ)
    os.environ.update(env)          # the kernel inherits this process's environment
    try:
        nbclient.NotebookClient(nb, timeout=600, kernel_name="python3",
                                resources={"metadata": {"path": str(work)}}).execute()
    finally:
        os.environ.clear()
        os.environ.update(old)
    outputs = [o for cell in nb.cells if cell.cell_type == "code" for o in cell.get("outputs", [])]
    assert not [o for o in outputs if o.output_type == "error"]
    text = "".join(o.get("text", "") for o in outputs if o.output_type == "stream")
    assert "converged" in text
    assert any("image/png" in o.get("data", {}) for o in outputs)      # the plot, inline
    assert any("text/html" in o.get("data", {}) for o in outputs)      # the video, inline
    # the module docstring shows once, as the first cell's text, not again as its value
    assert not [o for o in outputs if o.output_type == "execute_result"
                and "A first session with slom_mj" in str(o.get("data", {}).get("text/plain", ""))]
    import tomllib
    extras = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["optional-dependencies"]
    assert any(d.startswith("jupyterlab") for d in extras["jupyter"])   # the front end the docstring names
    assert "slom_mj[jupyter]" in (ROOT / "examples" / "quickstart.py").read_text()
    assert sorted(p.name for p in out.iterdir()) == ["closed_loop.png", "hops.gif"]
    assert list(work.iterdir()) == []                                  # nothing beside it


def test_results_as_tables(tmp_path):
    import pandas as pd
    rmap, fp = slom_mj.nominal_fixed_point("reference")
    res = slom_mj.run(rmap, slom_mj.build_controller("lqr"), fp.x, slom_mj.Terrain("UAN", 0.01),
                      max_hops=40, trajectory=True)
    df = res.to_dataframe()
    assert list(df["hop"]) == list(range(res.hops)) and np.allclose(df["ds"], res.u[:, 0])
    np.testing.assert_allclose(df[["theta", "ldot", "thetadot"]].to_numpy(), res.x[1:])
    tr = res.trajectory()
    assert np.all(np.diff(tr.t) >= 0)                       # one clock over the whole run
    tdf = tr.to_dataframe()
    assert {"hop", "t", "x_b", "y_b", "l", "theta", "ldot", "thetadot", "phase", "w_r"} <= set(tdf.columns)
    # one set of names: the hop table's state columns are the trajectory's at each take-off
    # (the last sample of hop k, the standard position before its take-off, is x(k+1))
    last = tdf.groupby("hop").tail(1).set_index("hop")
    np.testing.assert_allclose(last[["theta", "ldot", "thetadot"]].to_numpy(),
                               df[["theta", "ldot", "thetadot"]].to_numpy(), atol=1e-9)
    assert tdf.attrs["units"]["thetadot"] == "rad/s" and df.attrs["units"]["ds"] == "m"
    assert df.attrs["units"]["energy_landing_after"] == "J" and "hop" in tdf.attrs["units"]
    # every column of both tables has its unit ("" for text and flags), and they join on hop
    assert set(df.attrs["units"]) == set(df.columns) and set(tdf.attrs["units"]) == set(tdf.columns)
    joined = tdf.merge(df[["hop", "ds"]], on="hop")
    assert len(joined) == len(tdf) and joined["ds"].notna().all()
    sweep = slom_mj.to_dataframe(slom_mj.fixed_point_sweep("reference", [0.05]))
    assert sweep.loc[0, "theta"] == pytest.approx(slom_mj.thesis.FIXED_POINTS[0.05][0], rel=1e-3)
    assert isinstance(df, pd.DataFrame)


def test_basin_tables_as_csv_parquet_and_read_runs(tmp_path):
    import pandas as pd
    out = tmp_path / "runs.jsonl"
    args = ["--engine", "reference", "--disturbance", "UAN", "--resolution", "0.01", "--workers", "1",
            "--out", str(out), "--csv", str(tmp_path / "t.csv"), "--parquet", str(tmp_path / "t.parquet"),
            "--json"]
    assert basin.main(args) == 0
    csv = pd.read_csv(tmp_path / "t.csv")
    parquet = pd.read_parquet(tmp_path / "t.parquet")
    assert list(csv["height"]) == list(parquet["height"]) and csv.loc[0, "controller"] == "lqr"
    runs = basin.read_runs(str(out))
    assert runs and {"controller", "height", "survived", "status"} <= set(runs[0])
    assert len(basin.to_dataframe(runs)) == len(runs)


def test_main_table_explains_itself(capsys):
    assert basin.main(["--engine", "reference", "--disturbance", "DUTN", "--workers", "1"]) == 0
    text = capsys.readouterr().out
    row = next(line for line in text.splitlines() if line.startswith("lqr"))
    assert "-0.0850" in row and "criterion" in row           # DUTN's 31 % says why
    for words in ("height", "thesis", "hops", "UAN/DAN", "UDTN/DUTN", "criterion converge", "no-saturation"):
        assert words in text
    assert "None" not in text and "null" not in text


def test_progress_shows_in_logs_and_with_json_leaves_stdout_to_the_json(tmp_path):
    """The bar counts the runs against the cells' expected total, the cells done beside
    them, on standard error; with --json too (a tool silent for minutes looked hung),
    standard output holding the JSON alone."""
    base = [sys.executable, "-m", "slom_mj.basin", "--engine", "reference", "--disturbance", "UAN", "--disturbance", "DAN",
            "--resolution", "0.01", "--workers", "1"]
    logged = subprocess.run(base, capture_output=True, text=True, timeout=300)
    assert logged.returncode == 0 and "runs:" in logged.stderr and "2/2 cells" in logged.stderr, logged.stderr
    assert re.search(r"\d+ runs made", logged.stderr), logged.stderr
    quiet = subprocess.run(base + ["--json"], capture_output=True, text=True, timeout=300)
    assert quiet.returncode == 0 and "runs:" in quiet.stderr
    assert json.loads(quiet.stdout)["rows"]


def test_console_scripts():
    r = subprocess.run([str(BIN / "slom-fixedpoint"), "--json"], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["x"][0] == pytest.approx(1.39925, abs=1e-4)
    for name in ("slom-basin", "slom-validate", "slom-render", "slom-figures", "slom-view", "slom-report"):
        assert (BIN / name).exists(), name
    # a console script's messages carry the name the user typed
    r = subprocess.run([str(BIN / "slom-fixedpoint"), "--set", "bogus=1"], capture_output=True, text=True, timeout=300)
    assert r.returncode == 2 and r.stderr.startswith("slom-fixedpoint: error: --set 'bogus=1': unknown parameter")
    r = subprocess.run([str(BIN / "slom-basin"), "--version"], capture_output=True, text=True, timeout=300)
    assert r.stdout.startswith("slom-basin (slom_mj ")


def test_public_surface_version_and_citation():
    assert slom_mj.__version__ != "0+unknown"
    for name in slom_mj.__all__:
        assert getattr(slom_mj, name) is not None, name
    from importlib import metadata
    assert slom_mj.__version__ == metadata.version("slom_mj")
    assert (ROOT / "slom_mj" / "py.typed").exists()
    cff = (ROOT / "CITATION.cff").read_text()
    assert "Sayyad" in cff and "Indian Institute of Technology Bombay" in cff
    assert (ROOT / "LICENSE").read_text().startswith("MIT License")


def test_model_files(tmp_path):
    """scene.xml holds the world and includes slom.xml (the robot alone); its keyframe gait
    stands at the fixed point (Table 2.3's theta, the foot on the origin); an edit of a
    physical number in the file is said, not silently replaced."""
    import mujoco
    from slom_mj.mujoco_engine import MuJoCoEngine, ModelWarning, model_path
    assert model_path().name == "scene.xml"
    robot = (ROOT / "models" / "slom.xml").read_text()
    assert "terrain" not in robot.split("<worldbody>")[1] and "<light" not in robot
    m = mujoco.MjModel.from_xml_path(str(model_path()))
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, m.key("gait").id)
    mujoco.mj_forward(m, d)
    np.testing.assert_allclose(d.qpos[2], slom_mj.thesis.FIXED_POINTS[0.05][0], atol=1e-4)
    assert abs(d.site("foot_tip").xpos[2]) < 1e-4 and abs(d.site("foot_tip").xpos[0]) < 1e-4
    shutil.copytree(ROOT / "models", tmp_path / "models")
    edited = tmp_path / "models" / "slom.xml"
    edited.write_text(robot.replace('stiffness="2000"', 'stiffness="2500"'))
    with pytest.warns(ModelWarning, match=r"K_s \(joint 'leg' stiffness\) is 2500 in the file but 2000"):
        e = MuJoCoEngine(model_file=tmp_path / "models" / "scene.xml")
    assert e.model.jnt_stiffness[e.model.joint("leg").id] == 2000.0
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        MuJoCoEngine()                                      # the shipped files agree with Params


def test_the_model_stands_in_plain_mujoco():
    """models/scene.xml stepped by plain MuJoCo for 2 s from its keyframe gait (the fixed point,
    nothing controlling it): the hopper falls over, and it lands on the floor (the torso's and
    the leg's hulls collide with it; before they did, the torso sank to z = -0.565 m)."""
    import mujoco
    from slom_mj.mujoco_engine import model_path
    m = mujoco.MjModel.from_xml_path(str(model_path()))
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, m.key("gait").id)
    touched = set()
    for _ in range(round(2.0 / m.opt.timestep)):
        mujoco.mj_step(m, d)
        touched.update(m.geom(int(c.geom[k])).name for c in d.contact[: d.ncon] for k in (0, 1))
    assert touched - {"terrain", "foot"}, touched            # it fell, onto its hulls
    # every body above the floor, within the contact's penetration (millimetres at most)
    assert min(d.xpos[b][2] for b in range(1, m.nbody)) > 0.0
    hulls = [g for g in range(m.ngeom) if m.geom_contype[g] and m.geom(g).name != "terrain"]
    for g in hulls:
        assert d.geom_xpos[g][2] > -1e-3, m.geom(g).name


def test_params_from_an_edited_model_file(tmp_path):
    """params_from_model reads the physical numbers of the MJCF file: the shipped file gives
    Params(); a file with the spring stiffened to 2500 N/m gives K_s = 2500, and the reference
    and MuJoCo engines then find the same, moved fixed point (the engines agree to about 1e-8
    at the default timestep), with no warning about the file."""
    from slom_mj import Params, make_engine, nominal_fixed_point, params_from_model
    from slom_mj.mujoco_engine import MuJoCoEngine
    assert params_from_model() == Params()
    shutil.copytree(ROOT / "models", tmp_path / "models")
    robot = (ROOT / "models" / "slom.xml").read_text()
    (tmp_path / "models" / "slom.xml").write_text(robot.replace('stiffness="2000"', 'stiffness="2500"'))
    scene = tmp_path / "models" / "scene.xml"
    p = params_from_model(scene)
    assert p == Params(K_s=2500.0)
    _, fp_default = nominal_fixed_point("reference")
    _, fp_ref = nominal_fixed_point(make_engine("reference", p))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        _, fp_mj = nominal_fixed_point(MuJoCoEngine(p, model_file=scene))
    assert np.max(np.abs(fp_ref.x - fp_default.x)) > 0.3        # ldot rises by 0.36 m/s
    np.testing.assert_allclose(fp_mj.x, fp_ref.x, rtol=0, atol=1e-7)


def test_a_gain_matrix_runs_as_the_state_feedback_it_is():
    """run(rmap, K, x_bar) with the LQR's own gain gives the LQR's run hop for hop, and the
    linearization hands python-control the same discrete system dlqr designed it on."""
    import control
    from slom_mj import Terrain, build_controller, linearize, nominal_fixed_point, run
    rmap, fp = nominal_fixed_point("reference")
    lqr = build_controller("lqr")
    terrain = Terrain("UAN", 0.03)
    by_name = run(rmap, lqr, fp.x, terrain)
    by_gain = run(rmap, lqr.K, fp.x, terrain)
    assert by_name.converged and by_gain.hops == by_name.hops
    # the same gain about the same fixed point: the same inputs and states, to rounding
    np.testing.assert_allclose(by_gain.u, by_name.u, rtol=0, atol=1e-9)
    np.testing.assert_allclose(by_gain.x, by_name.x, rtol=0, atol=1e-9)
    sys_ = linearize(rmap, fp.x, fp.u).to_statespace()
    assert sys_.isdtime(strict=True) and sys_.dt == 1
    # labelled with the map's names and units (chapter 4's map: the torque, and w_r in the state)
    assert sys_.state_labels == sys_.output_labels == ["theta [rad]", "ldot [m/s]", "thetadot [rad/s]"]
    assert sys_.input_labels == ["ds [m]"]
    from slom_mj import ReturnMap
    wheel = ReturnMap(rmap.engine, inputs=("tau",))
    x4 = np.append(fp.x, 0.0)
    wsys = linearize(wheel, x4, [0.0]).to_statespace()
    assert wsys.input_labels == ["tau [N m]"] and wsys.state_labels[-1] == "w_r [rad/s]"
    K, _, _ = control.dlqr(sys_.A, sys_.B, np.diag([1.0, 1.0, 10.0]), 200.0)
    np.testing.assert_allclose(K, lqr.K, rtol=1e-6)   # the same design model (its own linearization)


def test_results_print_short():
    """A closed loop of 200 hops, its hops, strides, maps and controllers print in a line or
    two (a notebook shows them), not their every record; a run shows its hop table as HTML."""
    from slom_mj import build_controller, linearize, nominal_fixed_point, run
    rmap, fp = nominal_fixed_point("reference")
    c = build_controller("lqr")
    res = run(rmap, c, fp.x, max_hops=200, until_converged=False)
    assert res.hops == 200
    for obj in (res, res.records[-1], res.records[-1].stride, rmap, c, linearize(rmap, fp.x, fp.u)):
        assert "object at 0x" not in repr(obj) and len(repr(obj)) < 400, repr(obj)
    assert repr(res).startswith("ClosedLoopResult(converged at hop ")
    html = res._repr_html_()
    assert html.count("<tr>") == 1 + 20 + 1    # the header, 20 hops and the row that says how many are left out
    assert "180 hops" in html


def test_the_guide_and_the_docstring_examples_run():
    """The user guide's code (docs/guide.md, in order, in one namespace) and the examples in
    the public entry points' docstrings run as written, with the outputs they show."""
    import doctest
    import importlib
    import re
    code = "\n".join(re.findall(r"```python\n(.*?)```", (ROOT / "docs" / "guide.md").read_text(), re.S))
    namespace: dict = {}
    exec(compile(code, "docs/guide.md", "exec"), namespace)
    assert namespace["res"].status in ("converged", "fell", "max_hops") and namespace["rows"]
    for name in ("slom_mj.engines", "slom_mj.terrain", "slom_mj.analysis", "slom_mj.closed_loop",
                 "slom_mj.params", "slom_mj.controllers.registry", "slom_mj.envs"):
        result = doctest.testmod(importlib.import_module(name), optionflags=doctest.NORMALIZE_WHITESPACE)
        assert result.failed == 0 and result.attempted > 0, (name, result)


def test_a_tool_says_when_its_first_stride_compiles_for_long():
    """A fresh environment compiles the reference stride for about a minute: a tool says so
    on standard error, once, when the process's first compiled call is still running after
    COMPILE_NOTE_S (here 0, and a call that waits until it has been said)."""
    code = """
import logging, threading
import slom_mj.reference.compiled_path as c
from slom_mj.program import _say_long_compiles
c.COMPILE_NOTE_S = 0.0
_say_long_compiles("slom-test")
said = threading.Event()
class Heard(logging.Handler):
    def emit(self, record):
        said.set()
c.COMPILE_LOG.addHandler(Heard())
c._call(lambda: said.wait(60))      # the first call: a compile in progress until it is said
c._call(lambda: None)               # later calls say nothing
"""
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert r.stderr.count("slom-test: compiling the reference engine's stride with numba") == 1, r.stderr
