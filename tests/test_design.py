"""The design tool: resumable evaluations, the best design never worse than the nominal,
and one-line errors."""
import json

import pytest

from slom_mj.design.__main__ import main

SMALL = ["--objective", "spectral-radius", "--vary", "K_s", "--vary", "d", "--maxiter", "2",
         "--popsize", "3", "--verify", "none", "--workers", "1", "--json"]


def _run(capsys, *args):
    assert main(list(args)) == 0
    out = capsys.readouterr()
    res = json.loads(out.out)
    res["stderr"] = out.err
    return res


def test_stored_evaluations_resume(tmp_path, capsys):
    store = tmp_path / "d.jsonl"
    first = _run(capsys, *SMALL, "--out", str(store))
    # every design scored, and the two designs' four basins
    assert first["computed"] >= first["evaluations"] >= 10 and first["from_store"] == 0
    lines = store.read_text().splitlines()
    header, records = lines[0], lines[1:]
    assert json.loads(header)["design_config"]["objective"]["kind"] == "spectral-radius"
    # a run killed after 5 evaluations, in the middle of writing the sixth
    store.write_text("\n".join([header] + records[:5]) + "\n" + records[5][:20])
    again = _run(capsys, *SMALL, "--out", str(store))
    assert again["from_store"] == 5 and again["computed"] == first["computed"] - 5
    assert again["best"]["values"] == first["best"]["values"]
    assert again["best"]["objective"] == first["best"]["objective"]
    assert "cut off a torn last line" in again["stderr"]
    # everything recorded: nothing runs
    done = _run(capsys, *SMALL, "--out", str(store))
    assert done["computed"] == 0 and done["from_store"] == first["computed"]
    assert done["best"]["values"] == first["best"]["values"]


def test_another_problem_is_refused_on_the_same_store(tmp_path, capsys):
    store = tmp_path / "d.jsonl"
    _run(capsys, *SMALL, "--out", str(store))
    with pytest.raises(SystemExit) as exc:
        main([*SMALL, "--seed", "1", "--out", str(store)])
    assert exc.value.code == 2
    assert "different configuration" in capsys.readouterr().err


def test_best_basin_design_is_never_worse_than_nominal(capsys):
    out = _run(capsys, "--vary", "K_s", "--maxiter", "1", "--popsize", "3", "--resolution", "0.005",
               "--verify", "none", "--workers", "1", "--json")
    assert out["best"]["value"] >= out["nominal"]["value"] > 0
    cells = out["basins"]["reference"]
    assert cells["nominal"]["UAN"]["height"] == out["nominal"]["value"]
    assert set(cells["best"]) == {"UAN", "DAN", "UDTN", "DUTN"}


@pytest.mark.parametrize("args, words", [
    (["--vary", "nope"], "unknown parameter 'nope'"),
    (["--vary", "K_s:3000:1000"], "are empty"),
    (["--vary", "K_s:a:b"], "NAME:LOW:HIGH"),
    (["--vary", "h:0.2:0.6"], "breaks a rule"),
    (["--vary", "K_s", "--vary", "K_s"], "varied twice"),
    (["--span", "1.5"], "--span"),
    (["--objective", "survival"], "survival on rough terrain is its own study, python -m slom_mj.robust"),
    (["--vary", "d:nan:1"], "the bounds nan:1 must be finite numbers"),
    (["--objective", "nope"], "choose one of basin, spectral-radius"),
    (["--controller", "nope"], "--controller 'nope'"),
    (["--disturbance", "nope"], "--disturbance 'nope'"),
    (["--verify", "nope"], "--verify 'nope'"),
    (["--maxiter", "0"], "--maxiter 0"),
])
def test_bad_input_is_one_line(args, words, one_line_error):
    one_line_error(main, args + ["--workers", "1"], words)
