"""Default horizons of `acvf simulate`: 15 s for y = f(x) (Table I), 30 s for implicit and parametric curves."""

import json

from acvf_design.commands import cli


def _simulate(capsys, *args):
    assert cli.main(["simulate", *args, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def test_explicit_path_defaults_to_table1_horizon(capsys):
    result = _simulate(capsys)
    assert result["duration_s"] == 15.0
    assert abs(result["settling_time_s"] - 4.24) <= 0.01


def test_issue_8_circle_clockwise_settles_on_the_default_curve_horizon(capsys):
    result = _simulate(capsys, "--path", "implicit: x**2 + y**2 - 2500", "--direction", "cw", "--start=90,40,180")
    assert result["duration_s"] == 30.0
    assert result["settled"] is True
    assert 15.0 < result["settling_time_s"] < 30.0  # after the Table I horizon: a 15 s default would report "did not settle"


def test_an_explicit_duration_wins(capsys):
    result = _simulate(capsys, "--path", "implicit: x**2 + y**2 - 2500", "--direction", "cw", "--start=90,40,180", "--duration", "5")
    assert result["duration_s"] == 5.0
    assert result["settled"] is False
