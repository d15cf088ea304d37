"""What the fourth red-team pass's re-check still found unclear: a hand-made Linearization
whose shapes or names do not fit, or that is changed after it was built; the thesis's
printed design asked for another hopper; a benchmark's standard output closed or full; a
tool's child process started with standard error closed."""
import contextlib
import dataclasses
import os
import shutil
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

from slom_mj import Params, ThesisDesignWarning, build_controller
from slom_mj.errors import InputError
from slom_mj.linearization import Linearization

ROOT = Path(__file__).resolve().parent.parent


def _lin(n=3, m=1, **changes):
    fields = dict(A=np.eye(n), B=np.ones((n, m)), x=np.zeros(n), u=np.zeros(m), dx=np.ones(n), du=np.ones(m))
    fields.update(changes)
    return Linearization(**fields)


def _models_with(tmp_path, *edits) -> str:
    """A copy of models/ with each (old, new) replaced once in slom.xml; the scene's path."""
    folder = tmp_path / "m"
    folder.mkdir()
    for f in ("scene.xml", "slom.xml"):
        text = (ROOT / "models" / f).read_text()
        if f == "slom.xml":
            for old, new in edits:
                assert old in text, old
                text = text.replace(old, new, 1)
        (folder / f).write_text(text)
    return str(folder / "scene.xml")


@pytest.mark.parametrize("make, words", [
    (lambda: _lin(5), "5 states and 1 inputs; the return map has 1 to 4 states"),
    (lambda: _lin(3, 3), "3 states and 3 inputs; the return map has 1 to 4 states (theta, ldot, thetadot, "
                         "w_r) and 1 or 2 inputs (ds, tau)"),
    (lambda: _lin(3, 2, inputs=("ds",)), "inputs=('ds',) for 2 inputs: name each of them once"),
    (lambda: _lin(3, 1, states=("theta", "theta", "ldot")), "states=('theta', 'theta', 'ldot') for 3 states"),
    (lambda: _lin(3, 1, states=("theta", "ldot")), "states=('theta', 'ldot') for 3 states"),
    (lambda: _lin(3, 1, inputs=("theta",)), "unknown name 'theta' among the inputs; inputs are ds, tau"),
    (lambda: _lin(3, 1, states="theta"), "states='theta': give a tuple of names"),
    (lambda: _lin(3, 1, dx=np.ones(2)), "dx (2,)"),
    (lambda: _lin(3, 1, du=[np.nan]), "must be finite numbers"),
])
def test_a_hand_made_linearization_that_does_not_fit_is_named(make, words):
    with pytest.raises(InputError) as exc:
        make()
    assert words in str(exc.value), str(exc.value)


def test_a_linearization_cannot_be_changed_after_it_is_built():
    """Its eigenvalues are A's: A (or any field) assigned or edited in place would leave
    them, and to_statespace's labels, describing another model."""
    lin = _lin(3, 1)
    with pytest.raises(dataclasses.FrozenInstanceError):
        lin.A = np.zeros((3, 3))
    for name in ("A", "B", "x", "u", "dx", "du", "eigenvalues"):
        with pytest.raises(ValueError, match="read-only"):
            getattr(lin, name)[0] = 7.0
    assert lin.states == ("theta", "ldot", "thetadot") and lin.inputs == ("ds",)
    assert lin.to_statespace().nstates == 3


def test_the_thesis_design_for_another_hopper_says_so():
    """build_controller(source="thesis") gives the printed gains and setpoint whatever the
    hopper: for another hopper (mu aside) a ThesisDesignWarning says so, naming it."""
    with warnings.catch_warnings():
        warnings.simplefilter("error", ThesisDesignWarning)
        build_controller("lqr", "thesis")
        build_controller("lqr", "thesis", Params(mu=0.5))
    with pytest.warns(ThesisDesignWarning, match=r"not this one's \(m_b = 3.3\)") as record:
        K = build_controller("lqr", "thesis", Params(m_b=3.3)).K
    assert record[0].filename == __file__            # it points at the caller
    np.testing.assert_array_equal(K, build_controller("lqr", "thesis").K)


def test_the_basin_tool_says_it_once_in_its_own_header(capfd):
    """--design thesis --set ...: the header names the hopper; no warning from the design."""
    from slom_mj import basin
    assert basin.main(["--design", "thesis", "--set", "m_b=3.3", "--engine", "reference", "--disturbance",
                       "UAN", "--workers", "1"]) in (0, None)
    out, err = capfd.readouterr()
    assert "hopper: m_b = 3.3, not the thesis's" in out
    assert "ThesisDesignWarning" not in err and "printed (A, B)" not in err, err


@pytest.mark.parametrize("redirect, words", [(">&-", "standard output is closed"),
                                             ("> /dev/full", "cannot write standard output")])
def test_a_benchmark_whose_standard_output_fails_says_so(redirect, words):
    """The benchmarks run as the tools do (`program.entry`): one line naming the file, status 2."""
    r = subprocess.run(f"{sys.executable} {ROOT / 'benchmarks' / 'ppo.py'} {redirect}", shell=True,
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2, r
    assert r.stderr.strip().splitlines() == [f"ppo.py: error: {words}"
                                             + (" (No space left on device)" if "full" in redirect else
                                                ": the results would be lost (give it a file or a pipe)")]


def test_a_tool_with_standard_error_closed_gives_its_children_one():
    """2>&-: the tool's standard error is /dev/null, inherited by what it starts (glfw's
    library probe, a child, failed without one, and the viewer with it, silently)."""
    xvfb = shutil.which("xvfb-run")
    assert xvfb, "setup.sh installs xvfb (Debian's xvfb) for this test"
    r = subprocess.run(f"{xvfb} -a -s '-screen 0 800x600x24' {sys.executable} -m slom_mj.view --model "
                       "--keyframe stand --frames 5 2>&-", shell=True, capture_output=True, text=True,
                       timeout=300, env=dict(os.environ, MUJOCO_GL="glfw"))
    assert r.returncode == 0, r
    assert "stepped scene.xml from its keyframe 'stand' for 5 frames" in r.stdout
    child = subprocess.run([sys.executable, "-c", "import sys\nfrom slom_mj.program import entry\n"
                            "def main():\n    import subprocess\n"
                            "    return subprocess.run([sys.executable, '-c', 'import sys; "
                            "sys.exit(sys.stderr is None)']).returncode\n"
                            "sys.exit(entry(main))"], stderr=subprocess.DEVNULL, timeout=60,
                           preexec_fn=lambda: os.close(2))
    assert child.returncode == 0


@pytest.mark.parametrize("args, words", [((float("nan"),), "input ds=nan: must be a finite number of m"),
                                         ((0.05, float("inf")), "input tau=inf: must be a finite number of N m"),
                                         (("0.05",), "input ds='0.05': must be a finite number of m"),
                                         ((True,), "input ds=True: must be a finite number of m")])
def test_inputs_that_are_not_finite_numbers_are_refused_where_they_are_made(args, words):
    """As a State is: every use refused them already, but the Inputs itself held a NaN."""
    from slom_mj.stride import Inputs, StateError
    with pytest.raises(StateError) as exc:
        Inputs(*args)
    assert str(exc.value) == words


# ---- the third pass (1,481 cases): what its new cases found

@pytest.mark.parametrize("field, value, words", [
    ("A", [[True] * 3] * 3, "A=[[True, True, True], [True, True, True], [True, True, True]]: must be an array of "
                            "real numbers, not booleans"),
    ("dx", [True] * 3, "not booleans"),
    ("A", [["0.5"] * 3] * 3, "not text"),
    ("A", np.eye(3) * (1 + 1j), "not complex numbers"),
    ("A", np.full((3, 3), np.datetime64("2020-01-01")), "not dates"),
    ("A", np.ma.masked_array(np.eye(3)), "A is a masked array: give plain numbers"),
    ("A", None, "A=None: must be an array of real numbers"),
    ("B", np.ones(3), "B (3,), x (3,)"),
    ("dx", -1e-3 * np.ones(3), "dx=[-0.001, -0.001, -0.001]: a band of central differences is positive"),
    ("du", [0.0], "du=[0.0]: a band of central differences is positive"),
    ("A", np.full((3, 3), 1e308), "A's eigenvalues are not finite"),
])
def test_a_linearization_holds_finite_real_numbers_and_positive_bands(field, value, words):
    with pytest.raises(InputError) as exc:
        _lin(3, 1, **{field: value})
    assert words in str(exc.value), str(exc.value)


def test_a_linearizations_copies_are_frozen_too_and_equal_by_value():
    """A copy or an unpickled Linearization is built anew (read-only arrays, eigenvalues of
    its A); two are equal where every array and name is, and hash alike."""
    import copy
    import pickle
    lin = _lin(3, 1)
    for twin in (copy.deepcopy(lin), copy.copy(lin), pickle.loads(pickle.dumps(lin))):
        assert twin == lin and hash(twin) == hash(lin) and len({lin, twin}) == 1
        with pytest.raises(ValueError, match="read-only"):
            twin.A[0, 0] = 99.0
    assert lin != _lin(3, 1, A=2 * np.eye(3)) and lin != _lin(3, 1, states=("theta", "thetadot", "ldot"))
    assert lin != "a Linearization"


def test_a_keyframe_is_chosen_by_a_name_and_its_time_is_a_number(tmp_path):
    from slom_mj.view import load_keyframe
    with pytest.raises(InputError, match=r"keyframe='': scene.xml has the keyframes gait, stand \(give one by its name\)"):
        load_keyframe(None, "")
    scene = _models_with(tmp_path, ('<key name="gait"', '<key name="gait" time="nan"'))
    with pytest.raises(InputError, match=r"keyframe 'gait' of scene.xml: its time \[nan\] must be finite"):
        load_keyframe(scene, "gait")


def test_the_hopper_is_named_to_12_digits():
    """K_s = 2000.0000001 read as "K_s = 2000", the thesis's own value, in the warning."""
    with pytest.warns(ThesisDesignWarning, match=r"\(K_s = 2000.0000001\)"):
        build_controller("lqr", "thesis", Params(K_s=2000.0000001))


def test_the_basin_json_and_the_map_say_which_hopper(tmp_path, capsys):
    """--json has no header line: the hopper goes in it (params, and the header's note),
    and in the map's JSON and line."""
    import json
    from slom_mj import basin
    args = ["--engine", "reference", "--controller", "lqr", "--disturbance", "UAN", "--resolution", "0.01",
            "--workers", "1", "--design", "thesis", "--set", "K_s=2500"]
    assert basin.main(args + ["--json"]) in (0, None)
    out = json.loads(capsys.readouterr().out)
    assert out["params"] == {"K_s": 2500.0} and out["design"] == "thesis"
    assert out["note"] == "hopper: K_s = 2500, not the thesis's (its column and the difference are the thesis's hopper's)"
    assert basin.main(["--engine", "reference", "--workers", "1", "--disturbance", "UAN", "--json"]) in (0, None)
    assert json.loads(capsys.readouterr().out)["note"] is None
    prefix = str(tmp_path / "map")
    assert basin.main(["--workers", "1", "--map", "0:0.01:2", "--design", "thesis", "--set", "K_s=2500",
                       "--map-out", prefix]) in (0, None)
    assert capsys.readouterr().out.splitlines()[-1] == "hopper: K_s = 2500, not the thesis's"
    saved = json.loads(Path(prefix + ".json").read_text())
    assert saved["params"] == {"K_s": 2500.0} and saved["note"] == "hopper: K_s = 2500, not the thesis's"


@contextlib.contextmanager
def _server(reply: bytes):
    """tcp://127.0.0.1:PORT of a local server that sends `reply` to each connection (b"":
    nothing) and holds it open."""
    import socket
    import threading
    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen(4)
    held = []

    def answer():
        while True:
            try:
                conn, _ = server.accept()
            except OSError:
                return
            held.append(conn)
            if reply:
                conn.sendall(reply)
    threading.Thread(target=answer, daemon=True).start()
    try:
        yield f"tcp://127.0.0.1:{server.getsockname()[1]}"
    finally:
        server.close()
        for conn in held:
            conn.close()


def _basin_on(address: str, capsys) -> str:
    from slom_mj import basin
    with pytest.raises(SystemExit) as exc:
        basin.main(["--engine", "reference", "--disturbance", "UAN", "--scheduler", address])
    assert exc.value.code == 2
    return capsys.readouterr().err


def test_an_address_that_answers_but_not_as_a_dask_scheduler_is_named(capsys):
    """The client read a message length from an HTTP reply and asked for 3 EiB: the line
    said "Unable to allocate 3.07 EiB" for an address that is not a scheduler."""
    with _server(b"HTTP/1.1 400 Bad Request\r\nContent-Length: 0\r\n\r\n" * 4) as address:
        err = _basin_on(address, capsys)
    assert f"cannot use {address!r} as a Dask scheduler: something answers there, but not in Dask's protocol" in err


BENCHMARK_FLAGS = [
    ("early_exit.py --engine nope", "argument --engine: invalid choice: 'nope'"),
    ("early_exit.py --workers 0", "argument --workers: '0': must be a whole number of at least 1"),
    ("early_exit.py --quick --resolution nan", "argument --resolution: 'nan': must be a positive finite number"),
    ("early_exit.py --quick --max-hops -1", "argument --max-hops: '-1': must be a whole number of at least 1"),
    ("early_exit.py --quick --workers 3", "--workers 3: --quick sets --workers itself; give one or the other"),
    ("floors.py --rounds 0", "argument --rounds: '0': must be a whole number of at least 1"),
    ("floors.py --quick --rounds 3", "--rounds 3: --quick sets --rounds itself"),
    ("floors.py --resolution -1", "argument --resolution: '-1': must be a positive finite number"),
    ("friction_basins.py --resolution 0", "argument --resolution: '0': must be a positive finite number"),
    ("friction_basins.py --workers -1", "argument --workers: '-1': must be a whole number of at least 1"),
    ("friction_basins.py --quick --resolution 0.02", "--resolution 0.02: --quick sets --resolution itself"),
    ("friction_basins.py --quick --out /dev/null/x",
     "argument --out: '/dev/null/x': lies in '/dev/null', which is not a folder"),
    ("friction_used.py --timesteps abc", "argument --timesteps: 'abc': give comma-separated positive timesteps"),
    ("friction_used.py --timesteps 0", "argument --timesteps: '0': give comma-separated positive timesteps"),
    ("friction_used.py --quick --timesteps 1e-3", "--quick sets --timesteps itself"),
    ("render_speed.py --frames 0", "argument --frames: '0': must be a whole number from 6 to 10000"),
    ("render_speed.py --size 0x0", "argument --size: '0x0': each side must be 1 to 4096 pixels"),
    ("render_speed.py --size abc", "argument --size: 'abc': give WIDTHxHEIGHT in pixels"),
    ("render_speed.py --size 99999x99999", "'99999x99999': each side must be 1 to 4096 pixels"),
    ("render_speed.py --quick --frames 8", "--frames 8: --quick sets --frames itself"),
    ("stance_timestep.py --rounds 0", "argument --rounds: '0': must be a whole number of at least 1"),
    ("startup.py --rounds -1", "argument --rounds: '-1': must be a whole number of at least 1"),
    ("ppo.py --seed -1", "argument --seed: '-1': must be a whole number of at least 0"),
    ("ppo.py --quick --timesteps 10", "--timesteps 10: --quick sets --timesteps itself"),
    ("timestep_convergence.py --quick --out tc.txt", "argument --out: 'tc.txt': the figure's file must end in one of"),
]


@pytest.mark.parametrize("command, words", BENCHMARK_FLAGS)
def test_a_benchmark_refuses_a_bad_flag_in_one_line_before_any_work(command, words, tmp_path):
    """Every flag checked by the parser (a value --quick would replace is refused beside
    it): one line naming the value and the rule, status 2, nothing on standard output."""
    script, *args = command.split()
    r = subprocess.run([sys.executable, str(ROOT / "benchmarks" / script), *args], capture_output=True, text=True,
                       timeout=120, cwd=tmp_path)
    assert r.returncode == 2 and r.stdout == "", r
    lines = [ln for ln in r.stderr.splitlines() if not ln.startswith(("usage:", " "))]
    assert len(lines) == 1 and words in lines[0], r.stderr


# ---- the re-check of the third pass: the variants its fixes missed

@pytest.mark.parametrize("field, value", [("A", [[0.5, True, 0.0], [0.0, 0.5, 0.0], [0.0, 0.0, 0.5]]),
                                          ("dx", [1e-3, True, 1e-3]), ("u", (np.True_,))])
def test_a_bool_among_a_linearizations_numbers_is_refused(field, value):
    """numpy makes a float array of a list mixing numbers and a bool: the bool was read as 1."""
    with pytest.raises(InputError, match=f"Linearization: {field}=.*: must be an array of real numbers, not booleans"):
        _lin(3, 1, **{field: value})


def test_linearizations_that_differ_by_the_sign_of_a_zero_are_equal():
    a, b = _lin(3, 1, x=np.zeros(3)), _lin(3, 1, x=-np.zeros(3))
    assert a == b and hash(a) == hash(b)


def test_a_keyframes_activation_is_a_number_too(tmp_path):
    """A model whose wheel motor has a filter (an activation): a keyframe with act="nan"
    was stepped, d.act NaN."""
    from slom_mj.view import load_keyframe
    scene = _models_with(tmp_path, ('<motor name="wheel_motor" joint="rotor" gear="-1" ctrlrange="-4 4"/>',
                                    '<general name="wheel_motor" joint="rotor" gear="-1" ctrlrange="-4 4" '
                                    'dyntype="filter" dynprm="0.01"/>'),
                         ('ctrl="0 0"/>', 'ctrl="0 0" act="nan"/>'))
    with pytest.raises(InputError, match=r"keyframe 'gait' of scene.xml: its act \[nan\] must be finite"):
        load_keyframe(scene, "gait")


def test_a_hopper_is_named_exactly():
    """2000 * (1 + 1e-13) read "K_s = 2000" at 12 digits: the shortest exact form now."""
    from slom_mj.params import overrides_text
    assert overrides_text(Params(K_s=2000 * (1 + 1e-13), m_b=3.3)) == "K_s = 2000.0000000001999, m_b = 3.3"
    assert overrides_text(Params(K_s=1999.9999999999998)) == "K_s = 1999.9999999999998"
    assert overrides_text(Params(K_s=2500.0)) == "K_s = 2500"


def test_the_basin_csv_carries_the_hopper_with_each_row(capsys):
    import csv
    import io
    from slom_mj import basin
    args = ["--engine", "reference", "--controller", "lqr", "--disturbance", "UAN", "--resolution", "0.01",
            "--workers", "1", "--design", "thesis", "--csv", "-"]
    assert basin.main(args + ["--set", "K_s=2500"]) in (0, None)
    rows = list(csv.DictReader(io.StringIO(capsys.readouterr().out)))
    assert [r["hopper"] for r in rows] == ["K_s = 2500"] and rows[0]["design"] == "thesis"
    assert basin.main(args) in (0, None)
    assert [r["hopper"] for r in csv.DictReader(io.StringIO(capsys.readouterr().out))] == [""]


@pytest.mark.parametrize("reply, words", [
    (b"", "it took the connection and said nothing for 6 s"),
    (b"\x01\x00\x00\x00\x00\x00\x00\x00\x01", "something answers there, but not in Dask's protocol"),
])
def test_a_server_that_is_not_a_dask_scheduler_is_named_within_seconds(reply, words, capsys):
    """One that took the connection and never spoke kept Client() waiting with no end."""
    with _server(reply) as address:
        err = _basin_on(address, capsys)
    assert f"cannot use {address!r} as a Dask scheduler: {words}" in err


BENCHMARK_FLAGS_MORE = [
    ("render_speed.py --frames 3", "argument --frames: '3': must be a whole number from 6 to 10000"),
    ("early_exit.py --quick --resolution 0.001", "--resolution 0.001: --quick sets --resolution itself"),
    ("early_exit.py --quick --res=0.001", "--resolution 0.001: --quick sets --resolution itself"),
]


@pytest.mark.parametrize("command, words", BENCHMARK_FLAGS_MORE)
def test_a_benchmark_refuses_a_flag_quick_sets_even_at_its_default(command, words, tmp_path):
    test_a_benchmark_refuses_a_bad_flag_in_one_line_before_any_work(command, words, tmp_path)


# ---- the fourth pass (294 new cases, 96.2 % clear): its eight

@pytest.mark.parametrize("tool", ["basin", "robust"])
def test_the_controllers_list_as_json_where_the_tool_has_json(tool):
    import json
    r = subprocess.run([sys.executable, "-m", f"slom_mj.{tool}", "--list-controllers", "--json"],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    listed = json.loads(r.stdout)["controllers"]
    assert listed[0] == {"name": "lqr", "chapter": 3, "inputs": ["ds"], "doc": "Discrete LQR of (3.7)."}


def test_the_controllers_list_after_the_whole_command_line_parsed():
    """It printed and exited inside the parser: view has no --json, and it was dropped."""
    r = subprocess.run([sys.executable, "-m", "slom_mj.view", "--list-controllers", "--json"],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and r.stdout == ""
    assert "python -m slom_mj.view: error: unrecognized arguments: --json" in r.stderr


def test_a_model_file_that_diverges_in_mujoco_is_named_not_shown(tmp_path):
    """view --model on a leg spring of 1e30 N/m said "stepped ... for 5 frames", rc 0,
    while MuJoCo reset the diverging state at every step."""
    from slom_mj.mujoco_engine.mjcf import ModelError
    from slom_mj.view import _step_checked, load_keyframe
    model, data = load_keyframe(_models_with(tmp_path, ('stiffness="2000"', 'stiffness="1e30"')), "gait")
    with pytest.raises(ModelError, match=r"model file 'scene.xml': MuJoCo's simulation diverged by t = 0.0005 s"):
        _step_checked(model, data, 8, "model file 'scene.xml'")
    model, data = load_keyframe(None, "gait")
    _step_checked(model, data, 200, "model file 'scene.xml'")          # the project's own file steps on


def test_a_masked_action_is_refused():
    from slom_mj.envs import HopperEnv
    env = HopperEnv("reference")
    env.reset(seed=0)
    with pytest.raises(InputError, match=r"HopperEnv.step action=.*: a masked array; give plain numbers"):
        env.step(np.ma.masked_array([0.05], mask=[True]))


def test_an_input_band_outside_the_inputs_range_is_named_as_the_band():
    from slom_mj import linearize, nominal_fixed_point
    from slom_mj.linearization import BandError
    rmap, fp = nominal_fixed_point("reference")
    with pytest.raises(BandError, match=r"input band ds=10: the stride from ds \+- 10 about the operating point "
                                        r"fails \(Delta s=10.05 m is outside"):
        linearize(rmap, fp.x, fp.u, du=[10.0])


def test_a_branch_tells_a_function_its_share_of_the_range():
    """continuation --passive's bar moves by whole branches (the first on mujoco took 18 s
    at 0/15): each branch tells the bar's note how far along its range it is."""
    from slom_mj import branch
    shares = []
    branch("reference", "d", 0.09, 0.11, progress=shares.append)
    assert shares == sorted(shares) and shares[-1] == 100 and len(shares) > 2


def test_a_text_parameters_rule_names_no_empty_unit():
    from slom_mj.params import ParameterError
    with pytest.raises(ParameterError) as e:
        Params(torque_profile="x")
    assert str(e.value).endswith("(rotor torque profile over flight phase 2)"), str(e.value)


def test_a_numpy_integer_seeds_the_environment_as_the_same_int_does():
    from slom_mj.envs import HopperEnv
    env = HopperEnv(init_noise=[0.01, 0.01, 0.01])
    a, _ = env.reset(seed=np.int64(7))
    b, _ = env.reset(seed=7)
    assert np.array_equal(a, b)
    for bad in (-1, 1.5, True, "7"):
        with pytest.raises(InputError, match="seed"):
            env.reset(seed=bad)


def test_a_fixed_point_search_may_start_from_a_state():
    from slom_mj import ReturnMap, State, make_engine
    from slom_mj.analysis import fixed_point
    rmap = ReturnMap(make_engine("reference"))
    x0 = np.array([1.39, 2.9, 0.14])
    a, b = fixed_point(rmap, [0.05], x0=State(*x0)), fixed_point(rmap, [0.05], x0=x0)
    assert np.array_equal(a.x, b.x)


def test_the_robust_table_prints_a_small_roughness_as_given():
    r = subprocess.run([sys.executable, "-m", "slom_mj.robust", "--controller", "lqr", "--engine", "reference",
                        "--sigma", "1e-12", "--trials", "1", "--hops", "2"], capture_output=True, text=True,
                       timeout=300)
    assert r.returncode == 0, r.stderr
    assert " 1e-12 " in r.stdout and " 0.000 " not in r.stdout.split("\n", 2)[2], r.stdout
