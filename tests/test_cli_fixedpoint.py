import json
import subprocess
import sys

import numpy as np

from slom_mj import fixedpoint
from slom_mj import thesis


def run(*args):
    return subprocess.run([sys.executable, "-m", "slom_mj.fixedpoint", *args],
                          capture_output=True, text=True, timeout=300)


def test_json_report(capsys):
    assert fixedpoint.main(["--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out) >= {"x", "u", "A", "B", "eigenvalues", "controllable", "engine", "params"}
    assert out["engine"] == "reference" and out["controllable"] is True
    np.testing.assert_allclose(out["x"], thesis.FIXED_POINTS[0.05], rtol=1e-3)
    assert all(len(z) == 2 for z in out["eigenvalues"])
    assert out["params"]["K_s"] == 2000.0


def _refuse(word):
    raise ValueError(f"{word} is not JSON")


def test_json_is_strict_json(capsys):
    """`mu = inf` was written as Infinity, which JSON does not have (JavaScript's JSON.parse
    refuses it): non-finite numbers are the strings "inf", "-inf", "nan"."""
    assert fixedpoint.main(["--json"]) == 0
    out = json.loads(capsys.readouterr().out, parse_constant=_refuse)
    assert out["params"]["mu"] == "inf" and float(out["params"]["mu"]) == float("inf")
    from slom_mj.outputs import json_text
    assert json_text({"a": [float("nan"), -float("inf"), np.float64(2.5), np.arange(2)]}) == \
        '{"a": ["nan", "-inf", 2.5, [0, 1]]}'


def test_set_reaches_the_model(capsys):
    assert fixedpoint.main(["--json", "--set", "K_s=2200"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["params"]["K_s"] == 2200.0
    assert abs(out["x"][1] - thesis.FIXED_POINTS[0.05][1]) > 1e-3  # a stiffer spring moves the gait


def test_model_file_is_the_model_and_set_applies_after_it(tmp_path, capsys):
    """--mjcf reads an edited MJCF (the spring at 2500 N/m): the fixed point is that of
    --set K_s=2500, and a --set after it wins."""
    import shutil
    from pathlib import Path
    models = Path(__file__).resolve().parent.parent / "models"
    shutil.copytree(models, tmp_path / "models")
    robot = tmp_path / "models" / "slom.xml"
    robot.write_text(robot.read_text().replace('stiffness="2000"', 'stiffness="2500"'))
    scene = str(tmp_path / "models" / "scene.xml")
    outs = []
    for args in (["--mjcf", scene], ["--set", "K_s=2500"], ["--mjcf", scene, "--set", "K_s=2000"], []):
        assert fixedpoint.main(["--json", *args]) == 0
        outs.append(json.loads(capsys.readouterr().out))
    assert outs[0]["params"]["K_s"] == 2500.0 and outs[0]["x"] == outs[1]["x"]
    assert outs[2]["x"] == outs[3]["x"] and outs[0]["x"] != outs[3]["x"]


def test_unknown_set_name_is_one_clear_line():
    r = run("--set", "Ks=1")
    assert r.returncode != 0
    assert r.stderr.strip().count("\n") == 0 and "unknown parameter 'Ks'" in r.stderr


def test_out_of_range_value_and_ds():
    r = run("--set", "m_b=-1")
    assert r.returncode != 0 and "m_b=-1.0 breaks the rule m_b > 0" in r.stderr
    assert "Traceback" not in r.stderr
    r = run("--ds", "0.25")
    assert r.returncode != 0 and "outside [0, 0.2] m" in r.stderr and "Traceback" not in r.stderr


def test_no_fixed_point_reports_residual(capsys):
    # Delta s = 0 gives no energy input: no periodic hopping exists.
    assert fixedpoint.main(["--ds", "0"]) == 1
    err = capsys.readouterr().err
    assert "no fixed point found" in err and "residual" in err
