"""Curves everywhere else: the optimal-control bound, verification, baselines and scenarios on implicit and parametric curves."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from acvf_design.analysis.ocp import OcpProblem, Transcription, law_runs, solve_ocp
from acvf_design.analysis.ocp.transcription import CURVE_WINDOW
from acvf_design.analysis.verify import Box, CurveBox, VerificationResult, VerifyOptions, medial_axis_mask, verify
from acvf_design.codegen.load import load_program
from acvf_design.commands.cli import main
from acvf_design.errors import ConfigError, ParameterError
from acvf_design.geometry.parametric import closest_parameter, project_points
from acvf_design.laws.derive import derive
from acvf_design.paths import parse_path
from acvf_design.sim.model import Model, ground_speed
from acvf_design.sim.scenarios import load_scenario, parse_scenario, scenario_names

CIRCLE = "implicit: x**2 + y**2 - 2500"
CIRCLE_P = "parametric: 50*cos(t), 50*sin(t); t in [0, 2*pi]"
ELLIPSE = "implicit: x**2/6400 + y**2/1600 - 1"
CASSINI = "implicit: (x**2 + y**2)**2 - 2*40**2*(x**2 - y**2) - (50**4 - 40**4)"
EIGHT = "parametric: 60*sin(t), 30*sin(2*t); t in [0, 2*pi]"
MODEL = Model()
START = (70.0, 20.0, math.pi)
HORIZON = 20.0
LAW_DT = 2e-3
#: The law's run is a feasible point of the discretised problem up to the discretisation (as in test_ocp).
DISCRETISATION_SLACK = 5e-3


def _strict_json(text):
    def refuse(name):
        raise AssertionError(f"{name} in JSON output")

    return json.loads(text, parse_constant=refuse)


# --------------------------------------------------------------------------------------------------------
# optimal-control bound
# --------------------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def circle_bounds():
    """The bound on the implicit and the parametric circle, same start and settle-by (the implicit law's settling time)."""
    out = {}
    settle_by = None
    for text in (CIRCLE, CIRCLE_P):
        spec = parse_path(text, direction="ccw")
        runs = law_runs(spec, START, MODEL, HORIZON, ["proposed"], dt=LAW_DT)
        m = runs[0].sim.metrics
        assert m.settled
        settle_by = settle_by if settle_by is not None else float(m.settling_time_s)
        problem = OcpProblem(spec, settle_by, START, MODEL, HORIZON, 250)
        out[text] = (solve_ocp(problem, runs=runs, perturbations=0, refine=False), runs[0].sim)
    return out


def test_circle_bound_is_below_the_law_that_settles_by_the_deadline(circle_bounds):
    for text, (result, sim) in circle_bounds.items():
        assert result.solver_status == "Solve_Succeeded", text
        (gap,) = result.laws
        assert gap.settles_by_deadline, text
        assert result.effort_best_found <= sim.metrics.control_effort * (1 + DISCRETISATION_SLACK), text
        assert result.curve is not None and result.curve["warnings"] == []
        json.dumps(result.to_dict(), allow_nan=False)


def test_implicit_and_parametric_circle_bounds_agree(circle_bounds):
    implicit, parametric = (circle_bounds[t][0].effort_best_found for t in (CIRCLE, CIRCLE_P))
    assert implicit == pytest.approx(parametric, rel=0.03)


def test_parametric_bound_uses_the_true_distance_and_the_curve_tangent(circle_bounds):
    result, _ = circle_bounds[CIRCLE_P]
    h = result.trajectory.history
    # ccw on the circle: e > 0 on the right of travel = outside, the signed distance r - R
    np.testing.assert_allclose(h["e"], np.hypot(h["x"], h["y"]) - 50.0, atol=1e-9)
    after = h["t"] >= result.problem.settle_by
    assert np.all(np.abs(h["e"][after]) <= 0.2 + 1e-3)
    # forward flight along the ccw tangent after t_s: chi_t = polar angle + 90 deg
    chi_t = np.arctan2(h["y"], h["x"]) + math.pi / 2
    np.testing.assert_allclose(np.cos(h["chi_t"] - chi_t), 1.0, atol=1e-9)
    assert np.all(np.cos(h["chi"][after] - h["chi_t"][after]) > 0)
    assert result.curve["max_error_gap_after_settle_by_m"] < 1e-6 and result.curve["min_fp_ratio_after_settle_by"] > 0.9


def test_parametric_window_fixes_the_parameter_before_settle_by_and_bounds_it_after():
    spec = parse_path(CIRCLE_P)
    tr = Transcription(spec, MODEL, 10.0, 20)
    states, _ = tr.rollout(START, np.zeros(20))
    w0 = tr.pack(states, np.zeros(20))
    curve_w = tr.unpack_curve(w0)
    np.testing.assert_allclose(
        curve_w,
        project_points(spec, states[0], states[1])
        + 2 * math.pi * np.round((curve_w - project_points(spec, states[0], states[1])) / (2 * math.pi)),
    )
    assert np.all(np.abs(np.diff(curve_w)) < math.pi)  # unwrapped
    b = tr.curve_bounds(w0, tr.bounds(START, 5.0))
    lbx, ubx = b["lbx"][tr.n_states + 20 :], b["ubx"][tr.n_states + 20 :]
    active = tr.times >= 5.0 - 1e-9
    np.testing.assert_array_equal(lbx[~active], curve_w[~active])
    np.testing.assert_array_equal(ubx[~active], curve_w[~active])
    np.testing.assert_allclose(ubx[active] - lbx[active], 2 * CURVE_WINDOW * 2 * math.pi)


def test_ocp_refuses_a_start_at_a_critical_point_and_warns_inside_a_guard():
    spec = parse_path(CIRCLE)
    with pytest.raises(ParameterError, match="critical point"):
        solve_ocp(OcpProblem(spec, 8.0, (0.0, 0.0, 0.0), MODEL, 15.0, 100), runs=[])
    inside = (1.0, 0.5, 0.0)  # within the 2 m guard disc around the centre
    result = solve_ocp(OcpProblem(spec, 10.0, inside, MODEL, 15.0, 150), laws=["proposed"], perturbations=0, refine=False)
    (warning,) = result.curve["warnings"]
    assert "guard region" in warning and "(0, 0) minimum" in warning
    assert result.curve["guard"]["critical_points"][0]["min_distance_m"] == pytest.approx(math.hypot(1.0, 0.5))


def test_cli_ocp_on_a_curve_takes_the_direction(capsys):
    base = ["ocp", "--path", ELLIPSE, "--start=120,-60,180", "--laws", "proposed", "--intervals", "150", "--perturbations", "0"]
    args = [*base, "--no-refine", "--duration", "20", "--dt", "0.002", "--json"]
    assert main([*args, "--direction", "cw"]) == 0
    out = _strict_json(capsys.readouterr().out)
    assert out["solver_status"] == "Solve_Succeeded" and out["curve"]["kind"] == "implicit"
    assert out["law"]["settles_by_deadline"] and out["law"]["control_effort"] >= out["effort_best_found"]
    assert main([*args, "--direction", "sideways"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("acvf: error:") and "direction" in err and "\n" not in err


# --------------------------------------------------------------------------------------------------------
# verification
# --------------------------------------------------------------------------------------------------------


def test_phi_squared_is_a_lyapunov_function_near_the_cassini_saddle_and_normalised_e_squared_is_not():
    r = verify(CASSINI, options=VerifyOptions(samples=2**13))
    assert r.manifold.lyapunov_function == "phi^2/2"
    assert r.manifold.violations == 0 and r.statuses["manifold"] == "no_violation_sampled"
    e2 = r.manifold_e2
    assert e2 is not None and e2.violations > 20
    region = e2.violation_region
    # growth only around the saddle (the prototype: within about +-19 x +-6 m)
    assert max(abs(v) for v in region["x_range"]) < 20.0 and max(abs(v) for v in region["y_range"]) < 7.0
    assert region["x_range"][1] - region["x_range"][0] > 20.0  # not only in the guard disc
    names = [g["name"] for g in r.guards.regions]
    assert any("saddle of phi at (0, 0)" in n for n in names) and sum("minimum of phi" in n for n in names) == 2
    assert r.reaching.max_abs_residual_sampled < 1e-9
    json.dumps(r.to_dict(), allow_nan=False)


def test_generalised_proposition_1_is_the_closed_form_on_the_manifold():
    """On chi = chi_d outside the guards, d/dt(phi^2/2) = -|phi| |grad phi| v_g (1 - exp(-k|e|)), both directions."""
    rng = np.random.default_rng(3)
    x, y = rng.uniform(-120, 120, 400), rng.uniform(-80, 80, 400)
    for direction in ("ccw", "cw"):
        d = derive(parse_path(ELLIPSE, direction=direction))
        f = load_program(d.analysis)
        params = {"k": 0.12, "eta": 1.0, "eps": 1.0, "alpha": 1.0, "mu": 1.0}
        chi_d = -np.asarray(f(x, y, np.zeros_like(x), np.full_like(x, 10.0), **params)["chi_tilde"])
        v_g = ground_speed(chi_d, 10.0, *MODEL.wind)
        out = f(x, y, chi_d, v_g, **params)
        keep = out["guard"] < 0.5
        phi = x**2 / 6400 + y**2 / 1600 - 1
        grad = np.hypot(2 * x / 6400, 2 * y / 1600)
        expected = -np.abs(phi) * grad * v_g * (1 - np.exp(-0.12 * np.abs(out["e"])))
        np.testing.assert_allclose(out["v1dot_manifold"][keep], expected[keep], rtol=1e-9, atol=1e-15)
        assert d.lyapunov_function == "phi^2/2"


def test_figure_eight_e_squared_decreases_outside_the_named_evolute_and_medial_axis():
    r = verify(EIGHT, options=VerifyOptions(samples=2**12))
    assert r.manifold.lyapunov_function == "e^2/2" and r.manifold.violations == 0
    assert r.manifold_e2 is None
    names = [g["name"] for g in r.guards.regions]
    assert any(n.startswith("evolute") for n in names) and any(n.startswith("medial axis") for n in names)
    assert r.manifold.projection_check_max_abs_w_star_minus_true < 1e-6


def test_medial_axis_is_the_set_of_points_with_two_closest_points():
    spec = parse_path("parametric: 80*cos(t), 40*sin(t); t in [0, 2*pi]")
    x = np.array([0.0, 30.0, -59.0, 30.0, 70.0, 0.0])
    y = np.array([0.0, 0.0, 0.0, 1.0, 0.0, 20.0])
    # the ellipse's medial axis is |x| <= 60, y = 0; (70, 0) is beyond its end, (30, 1) and (0, 20) off it
    np.testing.assert_array_equal(medial_axis_mask(spec, x, y), [True, True, True, False, False, False])


def test_verify_dispatches_curves_and_refuses_an_explicit_box():
    r = verify(CIRCLE, options=VerifyOptions(samples=256))
    assert isinstance(r, VerificationResult) and r.problem.kind == "implicit" and r.is_curve
    with pytest.raises(ParameterError, match=r"\(x, y, chi\)"):
        verify(CIRCLE, box=Box())
    with pytest.raises(ParameterError, match="proposed, proposed-sign; .gvf. is not one of them"):
        verify(CIRCLE, law="gvf")  # the Lyapunov analysis is the sliding-mode (proposed) laws'
    with pytest.raises(ParameterError, match="zero width"):
        CurveBox((1.0, 1.0), (0.0, 1.0))


def test_cli_verify_on_a_curve_json_contract(capsys):
    code = main(["verify", "--path", ELLIPSE, "--direction", "cw", "--samples", "4096", "--json"])
    assert code == 0
    out = _strict_json(capsys.readouterr().out)
    assert out["problem"]["direction"] == -1 and out["problem"]["box"]["y"] == [-80.0, 80.0]  # the curve's box grown by 40 m
    assert out["manifold"]["max_vdot"] < 0 and out["statuses"]["manifold"] == "no_violation_sampled"
    assert out["status"] == out["statuses"]["composite"] == "counterexample"  # the top-level status is Theorem 1's composite claim
    ce = out["composite"]["counterexample"]
    assert {"x", "y", "chi"} <= set(ce) and out["composite"]["max_vdot"] > 0
    assert main(["verify", "--path", ELLIPSE, "--samples", "64", "--box=-100,100,-60,60,0,90", "--json"]) == 0
    box = _strict_json(capsys.readouterr().out)["problem"]["box"]
    assert box["x"] == [-100.0, 100.0] and box["y"] == [-60.0, 60.0] and box["chi_deg"] == pytest.approx([0.0, 90.0])
    assert main(["verify", "--path", CIRCLE, "--box", "1,2,3"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("acvf: error:") and "--box needs 4 numbers" in err and "YMIN YMAX" in err and "\n" not in err


# --------------------------------------------------------------------------------------------------------
# baselines on curves
# --------------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("direction", ["ccw", "cw"])
def test_gvf_on_an_implicit_curve_is_the_tangent_plus_atan_of_the_raw_phi(direction):
    spec = parse_path(ELLIPSE, direction=direction)
    gvf = load_program(derive(spec, "gvf").program)
    prop = load_program(derive(spec, "proposed").program)
    rng = np.random.default_rng(1)
    x, y, chi = rng.uniform(-120, 120, 300), rng.uniform(-80, 80, 300), rng.uniform(-math.pi, math.pi, 300)
    v_g = np.full_like(x, 10.0)
    out = gvf(x, y, chi, v_g, k_e=0.3, k_n=1.0, alpha=1.0)
    ref = prop(x, y, chi, v_g, k=0.12, eta=1.0, eps=1.0, alpha=1.0)
    keep = out["guard"] < 0.5
    s = spec.direction
    phi = x**2 / 6400 + y**2 / 1600 - 1
    expected = ref["chi_t"] + np.arctan(0.3 * s * phi)
    np.testing.assert_allclose(np.cos(out["chi_d"] - expected)[keep], 1.0, atol=1e-12)
    np.testing.assert_allclose(np.sin(out["chi_d"] - expected)[keep], 0.0, atol=1e-12)


def test_gvf_is_finite_and_holds_course_exactly_at_a_critical_point():
    d = derive(parse_path(CIRCLE), "gvf")
    out = load_program(d.program, backend="math")(0.0, 0.0, 0.3, 10.0, k_e=1.0, k_n=1.0, alpha=1.0)
    assert out["guard"] == 1.0 and out["chi_c"] == 0.3 and all(math.isfinite(v) for v in out.values())


@pytest.mark.parametrize("direction", ["ccw", "cw"])
def test_npfg_and_l1_use_the_parametric_closest_point_and_the_point_at_distance_ahead(direction):
    spec = parse_path(CIRCLE_P, direction=direction)
    rng = np.random.default_rng(2)
    r, theta = rng.uniform(20, 90, 200), rng.uniform(-math.pi, math.pi, 200)
    x, y, chi = r * np.cos(theta), r * np.sin(theta), rng.uniform(-math.pi, math.pi, 200)
    w = closest_parameter(spec, x, y)
    v_g = np.full_like(x, 10.0)
    d = spec.direction
    npfg = load_program(derive(spec, "npfg").program)(x, y, chi, v_g, w, period=10.0, damping=0.7, w_x=0.0, w_y=0.0, alpha=1.0)
    # track error t x (p - p_c): > 0 left of travel; ccw the left is inside
    np.testing.assert_allclose(npfg["npfg_track_error"], -d * (r - 50.0), atol=1e-9)
    np.testing.assert_allclose(npfg["cp_residual"], 0.0, atol=1e-9)
    program = derive(spec, "l1").program
    program = program.subset((*program.outputs, "ref_yr"))
    l1 = load_program(program)(x, y, chi, v_g, w, period=17.0, damping=0.75, capture=math.pi / 4, alpha=1.0)
    near = np.abs(r - 50.0) < l1["l1_distance"]
    xr, yr = l1["ref_xr"], l1["ref_yr"]
    np.testing.assert_allclose(np.hypot(xr, yr)[near], 50.0, atol=1e-9)  # on the curve
    np.testing.assert_allclose(np.hypot(xr - x, yr - y)[near], l1["l1_distance"][near], rtol=1e-9)  # at distance L1
    ahead = d * (np.arctan2(yr, xr) - np.arctan2(y, x))
    assert np.all(np.sin(ahead[near]) > 0)  # ahead along the direction of travel


def test_closest_point_laws_refuse_implicit_curves_and_gvf_refuses_parametric_ones():
    for law in ("npfg", "l1"):
        with pytest.raises(ParameterError, match="parametric: X"):
            derive(parse_path(CIRCLE), law)
    with pytest.raises(ParameterError, match="no phi"):
        derive(parse_path(CIRCLE_P), "gvf")


# --------------------------------------------------------------------------------------------------------
# scenarios and compare
# --------------------------------------------------------------------------------------------------------


def test_curve_scenarios_ship_with_a_direction_and_stay_out_of_the_paper_list():
    assert {"curve_circle", "curve_ellipse_parametric"} <= set(scenario_names(include_curves=True))
    assert not {"curve_circle", "curve_ellipse_parametric"} & set(scenario_names())
    assert "table1" in scenario_names()
    scen = load_scenario("curve_circle")
    assert scen.direction == "ccw" and scen.spec().kind == "implicit" and scen.to_dict()["direction"] == "ccw"
    data = {
        "name": "x",
        "path": CIRCLE,
        "direction": "up",
        "duration": 1.0,
        "start": {"x": 90.0, "y": 40.0, "chi_deg": 180.0},
        "model": {"airspeed": 10.0, "wind_speed": 5.0, "wind_direction_deg": 30.0},
    }
    with pytest.raises(ConfigError, match="direction"):
        parse_scenario(data)
    data["direction"] = "cw"
    data["path"] = "0.008*x**2"
    with pytest.raises(ConfigError, match="explicit path"):
        parse_scenario(data)


def test_compare_flies_a_curve_scenario_in_its_direction(tmp_path):
    from acvf_design.analysis.compare import compare

    text = (
        'name = "cw"\npath = "implicit: x**2 + y**2 - 2500"\ndirection = "DIR"\nduration = 6.0\ndt = 0.002\n'
        'laws = ["proposed", "gvf", "npfg"]\n[start]\nx = 90.0\ny = 40.0\nchi_deg = 180.0\n'
        "[model]\nairspeed = 10.0\nwind_speed = 5.0\nwind_direction_deg = 30.0\n[params.gvf]\nk_e = 0.0012\n"
    )
    turns = {}
    for direction in ("ccw", "cw"):
        file = tmp_path / f"{direction}.toml"
        file.write_text(text.replace("DIR", direction))
        result = compare(load_scenario(file))
        assert result.row("npfg").error is not None and "parametric" in result.row("npfg").error
        for law in ("proposed", "gvf"):
            h = result.row(law).result.history
            last = slice(-len(h["t"]) // 5, None)  # the last 1.2 s, on the circle
            turns[direction, law] = float(np.sum((h["x"] * np.gradient(h["y"]) - h["y"] * np.gradient(h["x"]))[last]))
        json.dumps(result.to_dict(), allow_nan=False)
    for law in ("proposed", "gvf"):
        assert turns["ccw", law] > 0 > turns["cw", law], law


# --------------------------------------------------------------------------------------------------------
# the report's data
# --------------------------------------------------------------------------------------------------------


def test_curve_checks_gives_bounds_below_the_law_verdicts_and_a_figure():
    from acvf_design.studies.general_curves import VERIFY_CURVES, curve_checks

    c = curve_checks(directions=("ccw",), intervals=200, samples=2**10, baselines=False, duration=20.0, dt=LAW_DT, progress=False)
    assert [r["curve"] for r in c.ocp] == ["circle R = 50 m", "ellipse 80 x 40 m"]
    for r in c.ocp:
        assert r["solver_status"] == "Solve_Succeeded" and r["settle_by_s"] == pytest.approx(r["law_settling_time_s"])
        assert r["ratio"] >= 1 - DISCRETISATION_SLACK and r["refinement_rel_diff"] < 1e-2
    assert [r["curve"] for r in c.verification] == list(VERIFY_CURVES)
    kinds = {r["curve"]: r["lyapunov_function"] for r in c.verification}
    assert kinds["figure-eight 60 x 30 m"] == "e^2/2" and kinds["Cassini oval c = 40, a = 50"] == "phi^2/2"
    assert all(r["violations"] == 0 for r in c.verification)
    json.dumps(c.to_dict(), allow_nan=False)
    assert "| circle R = 50 m | ccw |" in c.markdown()
    assert len(c.figure.axes) == 3


def test_curve_table_with_a_coarse_recording_keeps_the_metrics_and_states_of_the_fine_run():
    from acvf_design.studies.curve_table import curve_cases, general_curves_table

    cases = (curve_cases()[0], curve_cases()[3])  # an implicit curve and the parametric figure-eight (its law carries a state), both on the kernel
    fine = general_curves_table(cases, directions=("ccw",), duration=4.0, figure=False, progress=False)
    coarse = general_curves_table(cases, directions=("ccw",), duration=4.0, figure=False, progress=False, history_dt=0.01)
    for a, b in zip(fine.rows, coarse.rows, strict=True):
        for key in ("settled", "settling_time_s", "control_effort", "peak_accel", "final_error_m"):
            assert (b[key] is None and a[key] is None) or b[key] == pytest.approx(a[key], rel=1e-9, abs=1e-9), key
        assert b["flags"] == a["flags"]
    assert [r["flags_dt_s"] for r in coarse.rows] == [0.01, 0.01] and all(r["metrics_dt_s"] == 1e-3 for r in coarse.rows)
    assert [r["flags_dt_s"] for r in fine.rows] == [1e-3, 1e-3]
    run, full = coarse.runs[0], fine.runs[0]
    assert run.dt == 1e-3 and coarse.metrics_of(run.label) is coarse.metrics[0] is run.metrics
    # the recorded samples are the 1 ms run's own states (not a second run at 10 ms), every 10 ms and at the settling steps
    steps = np.rint(run.history["t"] / 1e-3).astype(int)
    grid = steps[steps % 10 == 0]
    assert np.array_equal(grid, np.arange(0, 4001, 10)) and steps.size - grid.size <= 2 and full.history["t"].size == 4001
    for key in ("x", "y", "chi", "e", "a_u"):
        np.testing.assert_allclose(run.history[key], full.history[key][steps], rtol=0, atol=1e-9, err_msg=key)


def test_curve_flags_are_read_from_evenly_spaced_samples_only():
    from acvf_design.studies.curve_table import CurveCase, _evenly_spaced_flags, general_curves_table

    # a recorded history with two extra samples (the steps around a settling time) between the 10 ms ones
    t = np.array([0.0, 0.01, 0.02, 0.023, 0.024, 0.03])
    history = {"t": t, "guard": np.array([1.0, 1.0, 0.0, 1.0, 1.0, 0.0])}
    flags, spacing = _evenly_spaced_flags(history, 1e-3, 0.01)
    assert spacing == 0.01 and flags["guard_samples"] == 2 and flags["time_in_guard_s"] == pytest.approx(0.02)
    every = {"t": np.arange(5) * 1e-3, "guard": np.array([1.0, 1.0, 1.0, 0.0, 0.0])}
    assert _evenly_spaced_flags(every, 1e-3, 0.01) == (_evenly_spaced_flags(every, 1e-3, 1e-3)[0], 1e-3)
    # a start by the circle's centre (in the course-hold guard): the time in the guard, at 1 ms and every 10 ms of the same run
    case = (CurveCase("circle", "implicit: x**2 + y**2 - 2500", (0.3, 0.2, 0.0)),)
    fine, coarse = (
        general_curves_table(case, directions=("ccw",), duration=1.0, figure=False, progress=False, history_dt=h).rows[0]
        for h in (None, 0.01)
    )
    assert fine["flags"]["guard_at_start"] and coarse["flags"]["guard_at_start"]
    assert fine["flags"]["time_in_guard_s"] > 0.05
    assert abs(coarse["flags"]["time_in_guard_s"] - fine["flags"]["time_in_guard_s"]) <= coarse["flags_dt_s"] + 1e-12
