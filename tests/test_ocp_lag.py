"""The minimum-effort problem with a roll lag: the bank a state, the commanded bank the control (``acvf ocp --roll-tau``).

What is checked is what must hold whatever the optimum is: a lagged run of the proposed law that settles
by the deadline is a feasible point, so the best found is no larger than its effort (up to the
discretisation); the bank starts wings level; the rate and bank limits hold at the collocation points;
the replay flies the bank state's course rate, typed here from the coordinated-turn formula.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from cli_checks import one_line_error, run_cli

from acvf_design.analysis.ocp import OcpProblem, Transcription, law_runs, solve_ocp
from acvf_design.analysis.ocp.transcription import MAX_VIOLATION, UNLIMITED_BANK
from acvf_design.analysis.ocp.warm_starts import guess_from_history
from acvf_design.errors import ParameterError
from acvf_design.paths import parse_path
from acvf_design.sim.model import GRAVITY, Model, crab_cosine, ground_speed
from acvf_design.sim.simulate import TABLE1_START

PATH = "10*sin(0.05*x)"
TAU = 0.35
LAGGED = Model.from_degrees(10.0, 5.0, 30.0, roll_tau=TAU)
#: With the lag the proposed law never enters 0.2 m on Table I (a periodic error of ~0.5 m); it does enter 1 m.
BAND = 1.0
#: The law's run is not one of piecewise-constant commands: feasible up to the discretisation.
DISCRETISATION_SLACK = 1e-2
LAW_DT = 2e-3


@pytest.fixture(scope="module")
def lagged_run():
    (run,) = law_runs(PATH, TABLE1_START, LAGGED, 15.0, laws=["proposed"], dt=LAW_DT, band=BAND)
    return run


@pytest.fixture(scope="module")
def lagged_result(lagged_run):
    m = lagged_run.sim.metrics
    assert m.settled and m.settling_time_s is not None  # in the 1 m band
    problem = OcpProblem(PATH, m.settling_time_s + 0.05, TABLE1_START, LAGGED, 15.0, 150, band=BAND)
    return solve_ocp(problem, runs=[lagged_run], perturbations=0, refine=False, hold=None)


def test_the_best_found_is_at_most_the_lagged_law_that_settles_in_time(lagged_result, lagged_run):
    r = lagged_result
    assert r.solver_status in ("Solve_Succeeded", "Solved_To_Acceptable_Level")
    (gap,) = r.laws
    assert gap.settles_by_deadline  # the law's lagged run is a feasible point of the problem
    assert r.effort_best_found <= lagged_run.sim.metrics.control_effort * (1 + DISCRETISATION_SLACK)
    d = r.to_dict()
    json.dumps(d, allow_nan=False)
    assert d["band_m"] == BAND and d["roll"]["time_constant_s"] == TAU and d["roll"]["formulation"].startswith("exact")


def test_the_bank_starts_wings_level_and_the_replay_flies_its_course_rate(lagged_result):
    r = lagged_result
    states, controls = r.states, r.controls
    assert states.shape == (4, 151) and controls.shape == (150,)
    assert states[3, 0] == 0.0 and tuple(states[:3, 0]) == pytest.approx(TABLE1_START)
    assert np.all(np.abs(controls) <= UNLIMITED_BANK + MAX_VIOLATION)
    h = r.trajectory.history
    assert h["phi"][0] == 0.0
    wx, wy = LAGGED.wind
    v_g = ground_speed(h["chi"], LAGGED.airspeed, wx, wy)
    # a_u = v_g chi_dot = g tan(phi) cos(chi - psi): the coordinated turn at the bank state
    np.testing.assert_allclose(h["a_u"], GRAVITY * np.tan(h["phi"]) * crab_cosine(h["chi"], LAGGED.airspeed, wx, wy), rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(np.diff(h["chi"]) / r.trajectory.dt, h["chi_dot"][:-1], atol=5e-3)
    # the bank follows the held command through the lag: phi_dot = (phi_c - phi) / tau
    steps = len(h["t"]) // 150
    command = np.repeat(controls, steps)
    np.testing.assert_allclose(np.diff(h["phi"]) / r.trajectory.dt, ((command - h["phi"][:-1]) / TAU), atol=2e-2)
    assert r.trajectory.metrics.control_effort == pytest.approx(r.effort_best_found, rel=1e-3)
    assert np.all(v_g > 0)


def test_a_warm_start_from_a_lagged_run_carries_its_bank(lagged_run):
    tr = Transcription(parse_path(PATH), LAGGED, 15.0, 150)
    w = guess_from_history(tr, lagged_run.sim.history)
    states, controls = tr.unpack(w)
    h = lagged_run.sim.history
    np.testing.assert_allclose(states[3], np.interp(tr.times, h["t"], h["phi"]), atol=1e-12)
    # the commands invert the lag: rolled out from wings level they give back the run's bank at the nodes
    rolled, _ = tr.rollout(TABLE1_START, controls)
    assert np.max(np.abs(rolled[3] - states[3])) < 1e-3


@pytest.fixture(scope="module")
def limited():
    """A bank limit of 40 deg and a roll-rate limit of 45 deg/s on top of the lag."""
    model = Model.from_degrees(10.0, 5.0, 30.0, bank_limit_deg=40.0, roll_tau=TAU, roll_rate_limit_deg_s=45.0)
    problem = OcpProblem(PATH, 8.0, TABLE1_START, model, 15.0, 100, band=BAND)
    return model, solve_ocp(problem, laws=["proposed"], perturbations=0, refine=False, hold=None)


def test_the_rate_and_bank_limits_hold_at_the_collocation_points(limited):
    model, r = limited
    phi, command = r.states[3], r.controls
    rate = (command - phi[:-1]) / model.roll_tau  # the roll rate at the start of every interval, where it is largest
    assert np.max(np.abs(rate)) <= model.roll_rate_limit + MAX_VIOLATION
    assert np.max(np.abs(rate)) > 0.9 * model.roll_rate_limit  # the limit binds: the check is not vacuous
    assert np.max(np.abs(command)) <= model.bank_limit + MAX_VIOLATION
    assert np.max(np.abs(phi)) <= model.bank_limit + MAX_VIOLATION
    # and between them, in the finer replay
    h = r.trajectory.history
    assert np.max(np.abs(np.diff(h["phi"]))) / r.trajectory.dt <= model.roll_rate_limit * (1 + 1e-3)
    assert r.to_dict()["roll"]["rate_limit_deg_s"] == pytest.approx(45.0)


def test_a_roll_delay_is_a_relaxation_below_the_delayed_law_that_starts_wings_level():
    model = Model.from_degrees(10.0, 5.0, 30.0, roll_tau=TAU, roll_delay=0.1)
    (run,) = law_runs(PATH, TABLE1_START, model, 15.0, laws=["proposed"], dt=LAW_DT, band=BAND)
    assert run.sim.metrics.settled
    problem = OcpProblem(PATH, run.sim.metrics.settling_time_s + 0.05, TABLE1_START, model, 15.0, 60, band=BAND)
    r = solve_ocp(problem, runs=[run], perturbations=0, refine=False, hold=None)
    # the relaxation contains every trajectory the simulator's delayed lag flies, the law's among them
    assert r.effort_best_found <= run.sim.metrics.control_effort * (1 + DISCRETISATION_SLACK)
    states, controls = r.states, r.controls
    assert states.shape == (5, 61) and controls.shape == (2, 60)
    assert states[3, 0] == 0.0 and states[4, 0] == 0.0
    fraction = controls[1]
    assert np.all((fraction >= -MAX_VIOLATION) & (fraction <= 1 + MAX_VIOLATION))
    # the lag's target, between the bank and the delayed target 2d - phi_c, within the bank bound at both ends
    phi, d = states[3], states[4]
    for k in (slice(None, -1), slice(1, None)):
        target = phi[k] + fraction * (2 * d[k] - controls[0] - phi[k])
        assert np.max(np.abs(target)) <= UNLIMITED_BANK + MAX_VIOLATION
    assert r.to_dict()["roll"]["formulation"].startswith("relaxation") and r.to_dict()["roll"]["delay_s"] == 0.1
    assert r.effort_best_found == pytest.approx(r.trajectory.metrics.control_effort, rel=1e-2)


def test_no_roll_key_without_a_lag_and_a_max_with_a_lag_is_refused():
    r = solve_ocp(OcpProblem(PATH, 8.0, intervals=20), laws=["proposed"], perturbations=0, refine=False, hold=None)
    assert "roll" not in r.to_dict() and r.states.shape == (3, 21)
    with pytest.raises(ParameterError, match="roll lag .* or a_max, not both"):
        OcpProblem(PATH, 4.0, model=Model(roll_tau=0.5, a_max=5.0))
    with pytest.raises(ParameterError, match="roll lag or a_max, not both"):
        Transcription(parse_path(PATH), Model(roll_tau=0.5, a_max=5.0), 15.0, 20)


def test_cli_ocp_roll_tau_without_settle_by_takes_the_unlagged_settling_time(capsys):
    rc, out, err = run_cli(capsys, "ocp", "--roll-tau", "0.5", "--intervals", "100", "--laws", "proposed", "--no-refine",
                           "--perturbations", "0", "--jobs", "1", "--json")  # fmt: skip
    assert rc == 0, err
    payload = json.loads(out)
    assert "without the lag" in payload["settle_by_source"] and "does not settle within 0.2 m" in payload["settle_by_source"]
    assert payload["settle_by_s"] == pytest.approx(4.2479, abs=1e-3)  # the proposed law's settling time at tau = 0
    assert payload["roll"]["time_constant_s"] == 0.5 and payload["law"]["settles_by_deadline"] is False
    assert payload["effort_best_found"] > 0


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--band", "-1"], "settling band must be positive"),
        (["--roll-tau", "0.5", "--a-max", "5"], "roll lag (roll time constant 0.5 s) or a_max, not both"),
    ],
)
def test_cli_ocp_refuses_in_one_line(capsys, argv, message):
    rc, _, err = run_cli(capsys, "ocp", *argv)
    assert message in one_line_error(rc, err)


def test_the_bank_bound_is_inside_a_right_angle():
    assert 0 < math.pi / 2 - UNLIMITED_BANK < 1e-5
