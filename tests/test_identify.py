"""``acvf identify``: the roll model fitted on a JSBSim airframe, its cache, its file and its command line."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from acvf_design.errors import ParameterError
from acvf_design.sim.model import Model, roll_rates
from acvf_design.sixdof import RollIdentification, identify, load_identification
from acvf_design.sixdof.identification import DELAY_GAIN, MANOEUVRE, fit_roll, roll_response
from tests.cli_checks import json_error, one_line_error, run_cli


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    """A cache folder of this module's own, so that the first identification is flown and the second read back."""
    with pytest.MonkeyPatch.context() as mp:
        folder = tmp_path_factory.mktemp("identify_cache")
        mp.setenv("ACVF_CACHE_DIR", str(folder))
        yield folder


@pytest.fixture(scope="module")
def cub(cache):
    return identify("J3Cub", 25.0)


def test_roll_response_is_the_lag_with_its_rate_limit():
    t = np.arange(0.0, 3.0, 0.02)
    command = np.full_like(t, 0.5)
    free = roll_response(t, command, 0.3, None, 0.0, None)
    assert free == pytest.approx(0.5 * (1 - np.exp(-t / 0.3)), abs=1e-6)
    limited = roll_response(t, command, 0.3, 0.5, 0.0, None)
    ramp = t < 0.5  # (0.5 - φ)/τ exceeds 0.5 rad/s until φ = 0.35 at t = 0.7: a ramp at the limit first
    assert limited[ramp] == pytest.approx(0.5 * t[ramp], abs=1e-9)
    assert limited[-1] == pytest.approx(0.5, abs=1e-3)


def test_roll_response_flies_roll_rates_padé_delay():
    # the delayed target starts at -target (2d - φ_t with d = 0): the model first banks the other way
    t = np.arange(0.0, 0.2, 0.01)
    phi = roll_response(t, np.concatenate([[0.0], np.full(t.size - 1, 0.3)]), 0.2, None, 0.4, math.radians(45))
    assert phi[2] < 0.0
    rate, _ = roll_rates(0.0, 0.0, 0.3, 0.2, None, 0.4, math.radians(45), xp=math)
    assert rate == pytest.approx(-1.5)


def test_fit_recovers_a_model_response_with_a_delay():
    t = np.arange(0.0, 12.0, 0.02)
    cmd = np.where((t > 1.0) & (t < 5.0), 0.4, np.where(t > 7.0, -0.5, 0.0))
    bank = roll_response(t, cmd, 0.25, math.radians(70.0), 0.15, math.radians(30.0))
    fit = fit_roll(t, cmd, bank, math.radians(30.0), delay=True)
    assert fit.time_constant_s == pytest.approx(0.25, rel=1e-3)
    assert fit.rate_limit_deg_s == pytest.approx(70.0, rel=1e-3)
    assert fit.delay_s == pytest.approx(0.15, rel=1e-3)
    assert fit.fit_rms_deg < 1e-3
    never = fit_roll(t, 0.2 * cmd, roll_response(t, 0.2 * cmd, 0.25, None, 0.0, None), math.radians(30.0))
    assert never.rate_limit_deg_s is None  # a rate the response never reaches is not reported


def test_j3cub_fit_is_within_3_degrees_and_flown_then_cached(cub, cache):
    assert cub.source == "flown"
    assert cub.roll.fit_rms_deg < 3.0
    assert 0.05 < cub.roll.time_constant_s < 1.0
    assert cub.roll.rate_limit_deg_s is None or 10.0 < cub.roll.rate_limit_deg_s < 200.0
    if cub.roll.delay_s > 0:  # the delay is kept only where it lowers the first-order RMS by DELAY_GAIN
        assert cub.roll.fit_rms_deg <= cub.first_order.fit_rms_deg * (1 - DELAY_GAIN)
    else:
        assert cub.roll == cub.first_order
    # the history is the manoeuvre: its length and the commands' levels
    assert cub.history["t"][-1] == pytest.approx(sum(s for s, _ in MANOEUVRE))
    assert set(np.round(np.unique(cub.history["command_deg"]), 6)) == {round(30.0 * f, 6) for _, f in MANOEUVRE}
    # the fitted RMS is that of the model flown under the recorded command
    residual = cub.model_response() - cub.history["bank_deg"]
    assert math.sqrt(float(np.mean(residual**2))) == pytest.approx(cub.roll.fit_rms_deg, rel=1e-6)
    again = identify("J3Cub", 25.0)
    assert again.source == "cache" and again.roll == cub.roll
    files = list((cache / "identify").glob("J3Cub-25-*.json"))
    assert len(files) == 1
    other = identify("J3Cub", 25.0, (3.0, 90.0))  # another wind: another entry
    assert other.source == "flown" and len(list((cache / "identify").glob("J3Cub-25-*.json"))) == 2


def test_apply_sets_the_roll_fields_and_keeps_the_rest(cub):
    model = Model(airspeed=25.0, wind_speed=5.0, wind_direction=0.5, bank_limit=math.radians(30))
    lagged = cub.apply(model)
    assert lagged.roll_tau == cub.roll.time_constant_s
    assert lagged.roll_delay == cub.roll.delay_s
    rate = cub.roll.rate_limit_deg_s
    assert lagged.roll_rate_limit == (None if rate is None else pytest.approx(math.radians(rate)))
    assert (lagged.airspeed, lagged.wind_speed, lagged.wind_direction, lagged.bank_limit) == (25.0, 5.0, 0.5, math.radians(30))


def test_the_file_reads_back(cub, tmp_path):
    file = tmp_path / "roll.json"
    file.write_text(json.dumps(cub.to_dict()))
    back = load_identification(file)
    assert back.roll == cub.roll and back.first_order == cub.first_order
    assert (back.aircraft, back.airspeed_m_s, back.bank_limit_deg) == ("J3Cub", 25.0, 30.0)
    assert back.model_response() == pytest.approx(cub.model_response(), abs=1e-3)  # the history is kept to 1e-5 deg
    bare = tmp_path / "bare.json"
    bare.write_text(json.dumps({"roll": cub.to_dict()["roll"]}))
    with pytest.raises(ParameterError, match="no history"):
        load_identification(bare).plot()
    assert isinstance(load_identification(bare), RollIdentification)


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("not json", "not JSON"),
        ("[1, 2]", 'needs a JSON object with a "roll" object'),
        ('{"roll": 3}', "roll must be an object"),
        ('{"roll": {"rate_limit_deg_s": 10}}', "time_constant_s must be a finite number, got None"),
        ('{"roll": {"time_constant_s": 0.3, "rate_limit_deg_s": -5}}', "rate_limit_deg_s must be positive"),
        ('{"roll": {"time_constant_s": 0.3, "delay_s": "x"}}', "delay_s must be a finite number"),
        ('{"roll": {"time_constant_s": true}}', "time_constant_s must be a finite number"),
        ('{"roll": {"time_constant_s": 0.3}, "history": {"t": [0, 1], "command_deg": [0], "bank_deg": [0, 1]}}', "history must hold"),
    ],
)
def test_a_bad_file_is_one_line(tmp_path, text, match):
    file = tmp_path / "bad.json"
    file.write_text(text)
    with pytest.raises(ParameterError, match=match) as info:
        load_identification(file)
    assert "\n" not in str(info.value) and str(file) in str(info.value)
    with pytest.raises(ParameterError, match="cannot be read"):
        load_identification(tmp_path / "missing.json")


def test_cli_prints_json_and_writes_the_fit(cub, capsys, tmp_path):
    rc, out, err = run_cli(capsys, "identify", "--aircraft", "J3Cub", "--airspeed", "25", "--json")
    assert rc == 0, err
    doc = json.loads(out)
    assert doc["roll"] == cub.to_dict()["roll"] and doc["source"] == "cache"
    assert set(doc["roll"]) == {"time_constant_s", "rate_limit_deg_s", "delay_s", "fit_rms_deg"}
    assert (doc["aircraft"], doc["airspeed_m_s"], doc["wind"]) == ("J3Cub", 25.0, {"speed_m_s": 0.0, "direction_deg": 0.0})
    rc, out, err = run_cli(capsys, "identify", "--aircraft", "J3Cub", "--airspeed", "25", "--out", str(tmp_path / "id"))
    assert rc == 0, err
    assert "time constant" in out and "fit RMS" in out
    assert (tmp_path / "id" / "identify.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert load_identification(tmp_path / "id" / "identify.json").roll == cub.roll


@pytest.mark.parametrize(
    ("argv", "match"),
    [
        (["--airspeed", "-1"], "airspeed must be positive"),
        (["--aircraft", "no-such-plane"], "unknown aircraft"),
        (["--airspeed", "25", "--wind", "-3,0"], "wind speed must be non-negative"),
        (["--bank-limit", "95"], "bank limit must be between 0 and 90"),
    ],
)
def test_cli_refuses_bad_input_in_one_line(capsys, cache, argv, match):
    rc, out, err = run_cli(capsys, "identify", *argv, "--json")
    line = one_line_error(rc, err)
    assert match in line and json_error(out, line) == "ParameterError"


@pytest.mark.parametrize("aircraft", ["c172p", "c172x"])
def test_the_cessnas_fit_within_3_degrees(cache, aircraft):
    ident = identify(aircraft, 45.0)
    assert ident.roll.fit_rms_deg < 3.0
    assert ident.roll.fit_rms_deg <= ident.first_order.fit_rms_deg
