import json

from slom_mj import validate


def test_validate_json_side_by_side(capsys):
    assert validate.main(["--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out) == {"reference", "mujoco"}
    for name, rep in out.items():
        t2 = rep["test2_drop_landing_loss_J"]
        assert abs(t2["engine"] - t2["leg_kinetic_energy"]) / t2["leg_kinetic_energy"] < 5e-3, name
        imp = rep["impacts_at_fixed_point_J"]
        assert abs(imp["landing"] - imp["landing_rigid"]) / imp["landing_rigid"] < 5e-3, name
        assert abs(imp["takeoff"] - imp["takeoff_rigid"]) / imp["takeoff_rigid"] < 5e-3, name
        assert abs(rep["test5_natural_takeoff_l_m"]["engine"] - 0.6534) < 5e-4, name
