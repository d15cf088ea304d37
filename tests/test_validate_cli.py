import json

from slom_mj import validate


def test_validate_json_side_by_side(capsys):
    assert validate.main(["--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out["reports"]) == {"reference", "mujoco", "mujoco-contact"} and out["failed"] == 0
    for name, rep in out["reports"].items():
        t2 = rep["test2_drop_landing_loss_J"]
        assert abs(t2["engine"] - t2["leg_kinetic_energy"]) / t2["leg_kinetic_energy"] < 5e-3, name
        imp = rep["impacts_at_fixed_point_J"]
        assert abs(imp["landing"] - imp["landing_rigid"]) / imp["landing_rigid"] < 5e-3, name
        assert abs(imp["takeoff"] - imp["takeoff_rigid"]) / imp["takeoff_rigid"] < 5e-3, name
        assert abs(rep["test5_natural_takeoff_l_m"]["engine"] - 0.6534) < 5e-4, name
        assert all(c["passed"] for c in out["checks"][name]) and len(out["checks"][name]) == 13


def test_validate_table_says_pass_or_fail(capsys, monkeypatch):
    """Each check prints its tolerance and PASS or FAIL; a FAIL makes the exit status 1."""
    assert validate.main([]) == 0
    text = capsys.readouterr().out
    assert sum(line.endswith("  PASS") for line in text.splitlines()) == 39 and "39 of 39 checks PASS" in text
    tight = {name: {k: 0.0 for k in tol} for name, tol in validate.TOLERANCES.items()}
    monkeypatch.setattr(validate, "TOLERANCES", tight)
    assert validate.main([]) == 1
    assert "FAIL" in capsys.readouterr().out
