import math

import pytest

from slom_mj.params import Params, ParameterError, describe, field_names, parse_set


def test_derived_lengths_follow_table_2_2():
    p = Params()
    assert p.L_0 == pytest.approx(0.652, abs=1e-15)
    assert p.L_to == pytest.approx(0.650, abs=1e-15)
    assert p.S_0 == pytest.approx(0.402, abs=1e-15)
    assert p.L_to == pytest.approx(p.L_0 - p.delta, abs=1e-15)
    # derived, not stored: changing delta moves L_0 and leaves L_to
    q = p.replace(delta=0.004)
    assert q.L_0 == pytest.approx(0.654) and q.L_to == pytest.approx(0.650)


@pytest.mark.parametrize("name, value, words", [
    ("m_b", -3.0, "m_b=-3.0 breaks the rule m_b > 0"),
    ("m_l", 0.0, "m_l=0.0 breaks the rule m_l > 0"),
    ("delta", 0.0, "delta=0.0 breaks the rule delta > 0"),
    ("delta", -0.001, "delta=-0.001 breaks the rule delta > 0"),
    ("d", -0.1, "d=-0.1 breaks the rule d >= 0"),
    ("K_s", math.nan, "K_s=nan: must be finite"),
    ("h", 0.6, "h=0.6 breaks the rule h < L_L"),
    ("phase1_fraction", 1.5, "phase1_fraction=1.5 breaks the rule phase1_fraction in (0, 1)"),
    ("torque_profile", "sine", "torque_profile='sine' breaks the rule"),
    ("m_r", 4.0, "m_r=4.0 breaks the rule m_r < m_b"),
])
def test_invalid_values_name_field_value_and_rule(name, value, words):
    with pytest.raises(ParameterError) as err:
        Params(**{name: value})
    assert words in str(err.value)


def test_L_to_below_L_0_rule_is_reachable_through_delta():
    # L_to >= L_0 happens exactly when delta <= 0; the message names delta.
    with pytest.raises(ParameterError, match="delta"):
        Params(delta=-1e-9)


def test_frozen_and_parse_set():
    p = Params()
    with pytest.raises(Exception):
        p.m_b = 4.0  # type: ignore[misc]
    q = parse_set(["K_s=2500", "d=0.05"])
    assert q.K_s == 2500.0 and q.d == 0.05 and q.m_b == p.m_b
    with pytest.raises(ParameterError, match="unknown parameter 'Ks'"):
        parse_set(["Ks=1"])
    with pytest.raises(ParameterError, match="expected NAME=VALUE"):
        parse_set(["K_s"])
    with pytest.raises(ParameterError, match="'abc' is not a number"):
        parse_set(["K_s=abc"])


def test_every_field_documented():
    rows = describe()
    assert [r["name"] for r in rows] == field_names()
    assert all(r["doc"] and r["rule"] for r in rows)


@pytest.mark.parametrize("ds", [-0.01, 0.2001, math.inf, math.nan])
def test_ds_outside_spring_cavity(ds):
    with pytest.raises(ParameterError, match="Delta s"):
        Params().check_ds(ds)
