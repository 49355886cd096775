"""The inner loop holds the bank limit; each run is classified; the identified model's prediction beside the airframe."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy.stats import spearmanr

from acvf_design.sim.simulate import simulate
from acvf_design.sixdof.aircraft import BUNDLED
from acvf_design.sixdof.guided_flight import KINEMATIC_DT, FlightSetup, fly, scenario
from acvf_design.sixdof.inner_loop import InnerLoop, InnerLoopGains
from acvf_design.sixdof.outcome import RunMetrics, classify_run
from acvf_design.sixdof.trim import TrimState
from acvf_design.studies.sixdof import WITHIN, model_agreement, prediction_agreement, rank_correlation
from tests.cli_checks import run_cli

PATH, START = "10*sin(0.05*x)", (-100.0, -20.0, math.pi / 2)


@pytest.fixture(scope="module")
def cub_flight():
    """proposed on the scaled Table I path, J3Cub, 25 s, with the kinematic and the predicted runs."""
    return fly(PATH, "proposed", START, FlightSetup(aircraft="J3Cub", airspeed=25.0, duration=25.0), scale="auto", predicted=True)


@pytest.mark.parametrize(("aircraft", "duration"), [("J3Cub", 20.0), ("c172p", 30.0), ("c172x", 30.0)])
def test_the_bank_flown_stays_within_3_degrees_of_the_limit(aircraft, duration):
    # proposed-sign reverses from one limit to the other: the old loop overshot by 6-8 degrees here
    setup = FlightSetup(aircraft=aircraft, airspeed=BUNDLED[aircraft].default_airspeed, duration=duration)
    r = fly(PATH, "proposed-sign", START, setup, scale="auto", kinematic=False)
    assert r.sixdof.bank_saturation_fraction > 0.3  # the command sat at the limit: the case the limit is for
    assert r.sixdof.peak_bank_deg <= 30.0 + 3.0


def test_the_roll_command_is_slew_limited():
    trim = TrimState(0.5, -0.1, 0.0, 0.0, 0.05, 0.05, 0.0, 25.0, 0.0, (0.0, 0.0), 300.0)
    gains = InnerLoopGains()
    loop = InnerLoop(gains, trim, dt=0.02)
    level = {"phi": 0.0, "theta": 0.05, "p": 0.0, "q": 0.0, "r": 0.0, "beta": 0.0, "h": 300.0, "h_dot": 0.0, "airspeed": 25.0}
    refs = []
    for _ in range(30):
        loop.command(level, 0.5)
        refs.append(loop.roll_ref)
    steps = np.diff([0.0, *refs])
    assert np.max(steps) == pytest.approx(gains.roll_slew * 0.02)
    assert refs[-1] == pytest.approx(0.5)  # reached after 0.5 / (pi/2) s = 16 steps, then held
    free = InnerLoop(InnerLoopGains(roll_slew=0.0), trim, dt=0.02)
    free.command(level, 0.5)
    assert free.roll_ref == 0.5


@pytest.mark.parametrize(
    ("e", "kind"),
    [
        (lambda t: 30.0 * np.exp(-t / 4.0), "settled"),
        (lambda t: 30.0 * np.exp(-t / 16.0), "slow"),  # settles after 2/3 of the run
        (lambda t: 30.0 - 0.4 * t, "slow"),  # never settles, still shrinking
        (lambda t: 5.0 * np.sin(2 * np.pi * t / 6.0), "limit cycle"),
        (lambda t: 4.0 + 0.2 * np.sin(t), "steady offset"),
        (lambda t: 3.0 * np.exp(t / 15.0) * np.sin(t), "diverging"),
    ],
)
def test_each_behaviour_is_recognised(e, kind):
    t = np.linspace(0.0, 60.0, 3001)
    assert classify_run(t, e(t)).kind == kind


def test_a_limit_cycle_has_its_period_and_amplitude_and_lost_altitude_comes_first():
    t = np.linspace(0.0, 60.0, 3001)
    cycle = classify_run(t, 0.5 + 3.0 * np.sin(2 * np.pi * t / 7.5))
    assert cycle.period_s == pytest.approx(7.5, rel=0.02) and cycle.amplitude_m == pytest.approx(3.0, rel=0.01)
    assert "period 7.5 s, amplitude 3.0 m" in cycle.line
    h = 300.0 - t  # 60 m down by the end
    lost = classify_run(t, np.zeros_like(t), h, 300.0)
    assert lost.kind == "lost altitude" and "below the trimmed altitude" in lost.line


def test_the_predicted_run_is_simulate_on_the_identified_model(cub_flight):
    r = cub_flight
    ident = r.identification
    assert ident is not None and ident.aircraft == "J3Cub" and ident.wind_speed_m_s == 5.0
    sc = scenario(PATH, "proposed", START, 25.0, None, "auto")
    model = ident.apply(r.setup.model)
    assert model.roll_tau == ident.roll.time_constant_s and model.bank_limit == math.radians(30)
    run = simulate(sc.derivation, start=sc.start, model=model, params=sc.params, duration=25.0, dt=KINEMATIC_DT)
    assert np.array_equal(r.predicted_history["e"], run.history["e"])
    assert np.array_equal(r.predicted_history["bank"], run.history["phi"])
    # the lag slows the turn-in: the predicted bank trails the kinematic one at the start
    assert r.predicted_history["bank"][50] != r.kinematic_history["bank"][50]


def test_the_json_has_the_three_runs_with_the_same_metric_names(cub_flight):
    d = json.loads(json.dumps(cub_flight.to_dict(), allow_nan=False))
    names = {f for f in RunMetrics.__dataclass_fields__}
    assert set(d["predicted"]) == set(d["kinematic"]) == set(d["sixdof"]) == names
    assert list(d["behaviour"]) == ["kinematic", "predicted", "sixdof"]
    assert all(b["kind"] in ("settled", "slow", "limit cycle", "steady offset", "diverging", "lost altitude") for b in d["behaviour"].values())
    assert d["identification"]["roll"] == cub_flight.identification.roll.to_dict() and "history" not in d["identification"]


def test_fly_cli_prints_predicted_and_one_behaviour_line_per_run(capsys):
    rc, out, err = run_cli(capsys, "fly", "--scale", "auto", "--duration", "6")
    assert rc == 0, err
    assert "kinematic  predicted      6-DoF" in out and "predicted: the kinematic model with the identified roll" in out
    assert sum(line.strip().startswith(("kinematic:", "predicted:", "6-DoF:")) for line in out.splitlines()) == 4  # + the roll line
    rc, out, err = run_cli(capsys, "fly", "--scale", "auto", "--duration", "6", "--no-predicted", "--json")
    assert rc == 0, err
    d = json.loads(out)
    assert d["predicted"] is None and d["identification"] is None and list(d["behaviour"]) == ["kinematic", "sixdof"]


def test_agreement_is_spearman_with_unsettled_runs_last():
    model = [11.0, 25.0, None, 14.0, None]
    airframe = [12.0, 20.0, None, 30.0, 50.0]
    inf = [math.inf if v is None else v for v in model], [math.inf if v is None else v for v in airframe]
    assert rank_correlation(model, airframe) == pytest.approx(spearmanr(*inf).statistic)
    rows = [
        {"law": str(i), "predicted_settling_time_2m_s": m, "sixdof_settling_time_2m_s": a, "kinematic_settling_time_2m_s": a and a * 0.5}
        for i, (m, a) in enumerate(zip(model, airframe, strict=True))
    ]
    pred = model_agreement(rows, "predicted")
    assert pred["settled_airframe"] == ["0", "1", "3", "4"]
    assert pred["within"] == ["0"]  # 11 vs 12 is within 15 %; 25 vs 20 and 14 vs 30 are not
    assert pred["fraction_within"] == pytest.approx(0.25) and WITHIN == 0.15
    agreement = prediction_agreement(rows)
    assert agreement["target_met"] is False and agreement["predicted_better"] is False  # the kinematic ranking is perfect here
    assert "is not met by the identified model" in agreement["statement"]


@pytest.mark.slow
def test_the_report_scenario_prediction_against_the_airframe():
    """The 6-DoF section's scenario (Table I on J3Cub, light turbulence, 40 s, every law): what is computed, and how it compares."""
    from acvf_design.studies.sixdof import sixdof_table1

    study = sixdof_table1()
    rows, agreement = study.data["rows"], study.data["prediction"]
    study.close()
    six = [r["sixdof_settling_time_2m_s"] for r in rows]
    for model in ("kinematic", "predicted"):
        times = [r[f"{model}_settling_time_2m_s"] for r in rows]
        got = agreement["bands"]["2m"][model]
        big = [math.inf if v is None else v for v in times], [math.inf if v is None else v for v in six]
        assert got["spearman"] == pytest.approx(spearmanr(*big).statistic)
        within = [r["law"] for r, m, a in zip(rows, times, six, strict=True) if a is not None and m is not None and abs(m - a) <= 0.15 * a]
        assert got["within"] == within
        assert got["fraction_within"] == pytest.approx(len(within) / sum(a is not None for a in six))
    pred, kin = agreement["bands"]["2m"]["predicted"], agreement["bands"]["2m"]["kinematic"]
    # measured: the identified model ranks the laws' settling as the airframe does better than the kinematic model, and puts more
    # of the laws that settle on the airframe within 15 % of its time; the target (rho >= 0.8, >= 80 % within 15 %) is met
    assert pred["spearman"] > kin["spearman"] and pred["fraction_within"] > kin["fraction_within"]
    assert agreement["predicted_better"] is True
    assert agreement["target_met"] is (pred["spearman"] >= 0.8 and pred["fraction_within"] >= 0.8) is True
    assert ("is met by the identified model" in agreement["statement"]) is agreement["target_met"]
