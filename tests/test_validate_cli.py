import json

from slom_mj import validate


def test_validate_json_side_by_side(capsys):
    assert validate.main(["--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out["reports"]) == {"reference", "mujoco", "mujoco-contact"} and out["failed"] == 0
    # every check of Tests 1-6 passes at its engine's tolerance (tolerances.TESTS_TOL)
    for name in out["reports"]:
        assert len(out["checks"][name]) == 13
        failed = [c for c in out["checks"][name] if not c["passed"]]
        assert failed == [], (name, failed)


def test_validate_table_says_pass_or_fail(capsys, monkeypatch):
    """Each check prints its tolerance and PASS or FAIL; a FAIL makes the exit status 1."""
    assert validate.main([]) == 0
    text = capsys.readouterr().out
    assert sum(line.endswith("  PASS") for line in text.splitlines()) == 39 and "39 of 39 checks PASS" in text
    tight = {name: {k: 0.0 for k in tol} for name, tol in validate.TOLERANCES.items()}
    monkeypatch.setattr(validate, "TOLERANCES", tight)
    assert validate.main([]) == 1
    assert "FAIL" in capsys.readouterr().out
