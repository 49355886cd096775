"""Stability verification: interval arithmetic, the three Lyapunov checks, Monte Carlo, and ``acvf verify``.

Independent checks use the paper's closed forms typed here (eqs. (6), (10), (24)), not the toolkit's
generated code, so a wrong derivation or a wrong sampler would show.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import sympy as sp

from acvf_design import symbols as sym
from acvf_design.analysis.branch_and_bound import prove_negative
from acvf_design.analysis.interval import IntervalDomainError, interval, interval_eval, lower, upper
from acvf_design.analysis.montecarlo import monte_carlo
from acvf_design.analysis.verify import (
    E_BOX,
    STATUS_CERTIFIED,
    STATUS_COUNTEREXAMPLE,
    Box,
    VerifyOptions,
    composite_expression,
    manifold_expression,
    verify,
)
from acvf_design.commands.cli import main
from acvf_design.errors import ParameterError, PathDomainError
from acvf_design.laws.derive import derive
from acvf_design.sim.model import Model, ground_speed

PATH = "10*sin(0.05*x)"
MODEL = Model.from_degrees(10.0, 5.0, 30.0)
WX, WY = MODEL.wind


def run(path, law="proposed", params=None, model=None, box=None, **settings):
    """:func:`verify` with the settings of :class:`VerifyOptions` as keywords."""
    return verify(path, law, params, model, box, options=VerifyOptions(**settings))


def paper_vdot(x, y, chi, k=0.12, eta=1.0, eps=1.0, mu=1.0):
    """V̇ = e ė − μ η χ̃ sat(χ̃/ε) from eqs. (4), (6), (7) and (24), typed independently of the toolkit."""
    e = 10 * np.sin(0.05 * x) - y
    chi_t = np.arctan(0.5 * np.cos(0.05 * x))
    v_g = ground_speed(chi, 10.0, WX, WY)
    e_dot = v_g * np.sin(chi_t - chi) / np.cos(chi_t)
    chi_d = np.where(
        e <= 0,
        chi_t - np.pi / 2 + np.arccos(1 - np.exp(k * np.minimum(e, 0))),
        chi_t + np.pi / 2 - np.arccos(1 - np.exp(-k * np.maximum(e, 0))),
    )
    chi_tilde = np.angle(np.exp(1j * (chi - chi_d)))
    return e * e_dot - mu * eta * chi_tilde * np.clip(chi_tilde / eps, -1, 1)


@pytest.fixture(scope="module")
def default_result():
    return run(PATH, samples=8192, seed=3, montecarlo_cases=0)


# ------------------------------------------------------------------------------------------
# interval arithmetic
# ------------------------------------------------------------------------------------------


def test_interval_encloses_the_manifold_expression_on_random_boxes():
    derivation = derive(PATH)
    expr = manifold_expression(derivation, MODEL)
    k = sp.Symbol("k", positive=True)
    rng = np.random.default_rng(0)
    from acvf_design.codegen.load import load_program

    prog = load_program(derivation.analysis)
    for _ in range(20):
        x0 = rng.uniform(-150, 140)
        e0 = rng.uniform(0.05, 30)
        box_x, box_e = (x0, x0 + rng.uniform(0.1, 10)), (e0, e0 + rng.uniform(0.01, 5))
        enclosure = interval_eval(expr, {sym.x: interval(*box_x), E_BOX: interval(*box_e), k: interval(0.12)})
        xs = rng.uniform(*box_x, 200)
        es = rng.uniform(*box_e, 200)
        ys = 10 * np.sin(0.05 * xs) - es
        chi_d = np.arctan(0.5 * np.cos(0.05 * xs)) + np.arcsin(1 - np.exp(-0.12 * es))
        out = prog(xs, ys, chi_d, ground_speed(chi_d, 10.0, WX, WY), k=0.12, eta=1.0, eps=1.0, alpha=1.0, mu=1.0)
        values = out["v1dot_manifold"]
        assert np.all(values >= lower(enclosure)) and np.all(values <= upper(enclosure))


def test_interval_functions_are_sound_at_points_and_across_the_branch_cut():
    t = sp.Symbol("t", real=True)
    for value in (-0.99, -0.3, 0.0, 0.4, 1.0):
        for fn, ref in ((sp.asin, math.asin), (sp.atan, math.atan), (sp.acos, math.acos), (sp.tanh, math.tanh)):
            got = interval_eval(fn(t), {t: interval(value)})
            assert lower(got) <= ref(value) <= upper(got)
            assert upper(got) - lower(got) < 1e-14
    # atan2 on a box that straddles the negative x axis covers the whole circle
    y = sp.Symbol("y", real=True)
    got = interval_eval(sp.atan2(y, t), {y: interval(-0.1, 0.1), t: interval(-2.0, -1.0)})
    assert lower(got) <= -3.1 and upper(got) >= 3.1
    with pytest.raises(IntervalDomainError):
        interval_eval(sp.sqrt(t), {t: interval(-1.0, 1.0)})
    with pytest.raises(IntervalDomainError):
        interval_eval(sp.asin(t), {t: interval(0.5, 1.5)})


def test_branch_and_bound_certifies_refutes_and_gives_up_honestly():
    x = sp.Symbol("x", real=True)
    # -(x^2 - x + 0.3) < 0 on [0, 1] (its minimum gap is 0.05): the naive enclosure fails, bisection proves it.
    proof = prove_negative(-(x**2 - x + sp.Rational(3, 10)), [x], [(0.0, 1.0)])
    assert proof.status == "certified" and proof.boxes > 1 and proof.max_upper < 0
    # -(x^2 - x + 0.24) is positive at x = 0.5: refuted with a witness.
    proof = prove_negative(-(x**2 - x + sp.Rational(24, 100)), [x], [(0.0, 1.0)])
    assert proof.status == "refuted" and proof.witness_lower > 0
    # -(x - 0.5)^2 touches 0: it cannot be proven strictly negative, and it is not claimed.
    proof = prove_negative(-((x - sp.Rational(1, 2)) ** 2), [x], [(0.0, 1.0)], max_boxes=300)
    assert proof.status == "undecided" and proof.undecided_count > 0


# ------------------------------------------------------------------------------------------
# the three checks
# ------------------------------------------------------------------------------------------


def test_composite_counterexample_matches_the_papers_closed_form_and_is_proven(default_result):
    r = default_result.to_dict()
    assert r["status"] == STATUS_COUNTEREXAMPLE
    ce = r["composite"]["counterexample"]
    independent = float(paper_vdot(np.array(ce["x"]), np.array(ce["y"]), np.array(ce["chi"])))
    assert independent == pytest.approx(ce["vdot"], rel=1e-9)
    assert ce["vdot"] == r["composite"]["max_vdot"] > 0
    assert ce["proven_by_interval_arithmetic"] and ce["vdot_interval"][0] > 0
    # the failing step: e*edot > 0 off the manifold while V1dot < 0 on it at the same (x, e)
    assert ce["e_edot"] > 0 > ce["v1dot_manifold_same_x_e"]
    assert ce["e_edot"] + ce["mu_v2dot"] == pytest.approx(ce["vdot"], rel=1e-12)
    # the maximum over the box is at least the best sample, and refinement only improves it
    assert r["composite"]["max_vdot"] >= r["composite"]["max_vdot_sampled"]
    assert "Proposition 1" in default_result.verdict and "chi = chi_d" in default_result.verdict


def test_sampled_violation_count_agrees_with_the_independent_formula():
    result = run(PATH, samples=4096, seed=11, refine=False, certify=False, worst=4096)
    worst = result.to_dict()["composite"]["worst_samples"]
    xs = np.array([w["x"] for w in worst])
    ys = np.array([w["y"] for w in worst])
    chis = np.array([w["chi"] for w in worst])
    independent = paper_vdot(xs, ys, chis)
    np.testing.assert_allclose(independent, [w["vdot"] for w in worst], rtol=1e-9, atol=1e-9)
    borderline = int(np.sum(np.abs(independent) < 1e-9))
    assert abs(result.composite.violations - int(np.sum(independent > 0))) <= borderline
    assert 0.2 < result.composite.violation_fraction < 0.8


def test_manifold_is_proven_symbolically_and_matches_eq_10(default_result):
    m = default_result.to_dict()["manifold"]
    assert m["status"] == STATUS_CERTIFIED and m["proof"] == "symbolic"
    proof = m["symbolic_proof"]
    assert proof["factor_squared_is_1_plus_fprime_squared"] and proof["same_factor_both_sides"]
    # the factor is |grad phi| = sqrt(1 + f'^2) of this path: check it at a few x, independently
    x = sp.Symbol("x", real=True)
    factor = sp.sympify(proof["factor"], locals={"x": x})
    for xv in (-120.0, 0.0, 33.3):
        assert float(factor.subs(x, xv)) == pytest.approx(math.sqrt(1 + (0.5 * math.cos(0.05 * xv)) ** 2), rel=1e-12)
    assert m["certificate"] is None  # the interval certificate is the fallback, not needed here
    assert m["violations"] == 0 and m["max_vdot"] < 0
    # eq. (10) at the reported argmax: V1dot = -|e| v_g (1 - exp(-k|e|)) / cos chi_t with v_g along chi_d
    a = m["argmax"]
    chi_t = math.atan(0.5 * math.cos(0.05 * a["x"]))
    v_g = float(ground_speed(a["chi_d"], 10.0, WX, WY))
    eq10 = -abs(a["e"]) * v_g * (1 - math.exp(-0.12 * abs(a["e"]))) / math.cos(chi_t)
    assert eq10 == pytest.approx(m["max_vdot"], rel=1e-6, abs=1e-15)


def test_the_interval_certificate_names_its_scope_where_the_symbolic_proof_does_not_reduce():
    """A path whose quotient SymPy cannot show positive falls back to the interval certificate, whose scope is the box."""
    path = "exp(0.01*x) + sin(x)/(x**2 + 1)"
    box = Box(x=(-20.0, 20.0), e=(-10.0, 10.0))
    result = run(path, box=box, samples=1024, refine=False, max_boxes=4000).to_dict()
    m = result["manifold"]
    assert m["symbolic_proof"]["status"] != STATUS_CERTIFIED
    assert m["certificate"] is not None and m["certificate"]["method"].startswith("python-flint")
    if m["status"] == STATUS_CERTIFIED:
        assert m["proof"] == "interval" and "x in [-20, 20] m" in m["scope"] and "0.01 <= |e| <= 10 m" in m["scope"]
        assert "certified with interval arithmetic" in result["verdict"] and m["scope"] in result["verdict"]
    else:
        assert m["status"] in ("undecided", "no_violation_sampled")


def test_reaching_condition_is_proven_along_the_vector_field_and_18_fails_only_inside_the_layer(default_result):
    r = default_result.to_dict()["reaching"]
    assert r["status"] == STATUS_CERTIFIED and r["field_proof"]["status"] == STATUS_CERTIFIED and r["program_identity"]
    assert r["max_abs_residual_sampled"] < 1e-9
    assert r["literal_18_violations"] > 0  # inside |chi~| < eps the sat law gives -eta chi~^2/eps > -eta|chi~|
    assert r["max_vdot2_plus_eta_abs_chi_tilde_outside_layer"] <= 1e-9
    sign = run(PATH, "proposed-sign", samples=2048, refine=False, certify=False).to_dict()["reaching"]
    assert sign["status"] == STATUS_CERTIFIED and sign["literal_18_violations"] == 0


def test_the_field_proof_is_independent_of_the_programs_own_course_rate_term():
    """Differentiating chi~ along the field catches a wrong chi_d_dot: a law program with the term scaled is not proven."""
    from acvf_design.analysis.verify.symbolic import field_residual, reaching_field_proof

    derivation = derive(PATH)
    assert reaching_field_proof(derivation, MODEL)["status"] == STATUS_CERTIFIED
    residual = field_residual(derivation, MODEL)
    # numerically at a point the residual is 0 (to rounding), and the turn limit makes it non-zero where it binds
    point = {sym.x: 10.0, sym.y: 3.0, sym.chi: 0.4, sym.v_g: 12.0}
    gains = {p.symbol: v for p, v in zip(derivation.analysis.params, (0.12, 1.0, 1.0, 1.0, 1.0), strict=True)}
    assert abs(float(residual.xreplace({**point, **gains}))) < 1e-12
    limited = Model(10.0, 5.0, math.radians(30.0), a_max=0.05)
    assert reaching_field_proof(derivation, limited)["status"] == "not_attempted"
    # a command whose course-rate term is off by 1 % is not proven, although the program's own chi~dot output is unchanged
    law = derivation.law
    chi_c = derivation.program.expression("chi_c")
    wrong = chi_c + 0.01 * (chi_c - sym.chi)
    assert reaching_field_proof(derivation, MODEL, command=wrong)["status"] == "undecided"
    assert abs(float(field_residual(derivation, MODEL, command=wrong).xreplace({**point, **gains}))) > 1e-6
    assert law.switching == "sat"


def test_local_mu_threshold_separates_local_success_from_failure():
    small = Box(x=(-150.0, 150.0), e=(-1.0, 1.0))
    base = run(PATH, box=small, samples=2048, refine=False, certify=False)
    threshold = base.composite.local_mu_threshold
    # independent: max over the path of |grad phi| v_g(chi_t) eps / (4 k eta)
    xs = np.linspace(-150, 150, 4097)
    chi_t = np.arctan(0.5 * np.cos(0.05 * xs))
    expected = np.max(np.sqrt(1 + 0.25 * np.cos(0.05 * xs) ** 2) * ground_speed(chi_t, 10.0, WX, WY)) / (4 * 0.12)
    assert threshold == pytest.approx(expected, rel=1e-9)
    below = run(PATH, params={"mu": 0.5 * threshold}, box=small, samples=8192, worst=3)
    above = run(PATH, params={"mu": 1.5 * threshold}, box=small, samples=8192, worst=3)
    assert below.status == STATUS_COUNTEREXAMPLE
    region = below.composite.region.to_dict()
    assert region["c"] is None and region["certified"] is False
    assert below.composite.region.c < 1e-6  # violations arbitrarily close to the origin
    assert above.status == "no_violation_sampled" and above.composite.samples == 8192 and above.composite.violations == 0
    assert above.composite.region.limited_by == "the box's e range"
    assert "no violation in 8192 samples" in above.verdict


def test_region_estimate_is_below_every_sampled_violation():
    mu = 60.0
    result = run(PATH, params={"mu": mu}, samples=8192, worst=3, certify=False)
    region = result.to_dict()["composite"]["region"]["estimate"]
    assert result.status == STATUS_COUNTEREXAMPLE and 0 < region["c"] < 0.5 * 40.0**2
    assert region["violation_proven"]
    # every sampled violation lies at a level >= c (checked on the worst samples, independently)
    for w in result.composite.worst_samples:
        level = 0.5 * w["e"] ** 2 + 0.5 * mu * w["chi_tilde"] ** 2
        assert level >= region["c"] - 1e-9


def test_chunking_and_seeds_do_not_change_the_result():
    kw = {"samples": 3000, "refine": False, "certify": False, "seed": 5}
    a = run(PATH, chunk=3000, **kw).to_dict()
    b = run(PATH, chunk=256, **kw).to_dict()
    for key in ("max_vdot", "violations"):
        assert a["composite"][key] == b["composite"][key]
    assert a["manifold"]["max_vdot"] == b["manifold"]["max_vdot"]
    grid = run(PATH, design="grid", samples=1000, refine=False, certify=False).to_dict()
    assert grid["sampling"]["per_axis"] == 10 and grid["composite"]["samples"] == 1000


def test_composite_expression_agrees_with_the_sampled_program():
    derivation = derive(PATH)
    expr = composite_expression(derivation, MODEL)
    consts = {p.symbol: v for p, v in zip(derivation.analysis.params, (0.12, 1.0, 1.0, 1.0, 1.0), strict=True)}
    for x, e, chi in ((3.0, 2.0, 0.4), (-80.0, -12.0, 2.9), (140.0, 35.0, -3.0)):
        enclosure = interval_eval(
            expr, {sym.x: interval(x), E_BOX: interval(e), sym.chi: interval(chi), **{k: interval(v) for k, v in consts.items()}}
        )
        value = float(paper_vdot(np.array(x), np.array(10 * math.sin(0.05 * x) - e), np.array(chi)))
        assert lower(enclosure) - 1e-9 <= value <= upper(enclosure) + 1e-9


# ------------------------------------------------------------------------------------------
# Monte Carlo
# ------------------------------------------------------------------------------------------


def test_monte_carlo_fraction_distribution_and_worst_case():
    derivation = derive(PATH)
    box = Box(x=(-100.0, -50.0), e=(-30.0, 30.0))
    params = {"k": 0.12, "eta": 1.0, "eps": 1.0, "alpha": 1.0, "mu": 1.0}
    long = monte_carlo(derivation, params, MODEL, box, n=6, duration=15.0, dt=2e-3, seed=2)
    d = long.to_dict()
    assert d["settled_fraction"] == 1.0 and d["settled"] == 6
    times = long.settling_times
    assert d["worst"]["settling_time_s"] == pytest.approx(np.max(times))
    assert d["settling_time_quantiles_s"]["p0"] <= d["settling_time_quantiles_s"]["p50"] <= d["settling_time_quantiles_s"]["p100"]
    assert sum(d["settling_time_histogram"]["counts"]) == 6
    short = monte_carlo(derivation, params, MODEL, box, n=6, duration=1.0, dt=2e-3, seed=2).to_dict()
    assert short["settled_fraction"] < 1.0 and short["worst"]["settled"] is False and short["worst"]["settling_time_s"] is None
    json.dumps(short, allow_nan=False)


# ------------------------------------------------------------------------------------------
# bad input and the command line
# ------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"params": {"mu": 0.0}}, "mu must be positive"),
        ({"params": {"mu": -1.0}}, "mu must be positive"),
        ({"params": {"k": 0.0}}, "k must be positive"),
        ({"samples": 0}, "samples"),
        ({"design": "lhs"}, "design"),
    ],
)
def test_bad_verify_arguments_are_parameter_errors(kwargs, message):
    with pytest.raises(ParameterError, match=message):
        run(PATH, **kwargs)


def test_bad_boxes_are_parameter_errors():
    with pytest.raises(ParameterError, match="zero width"):
        Box(x=(1.0, 1.0))
    with pytest.raises(ParameterError, match="upper end below"):
        Box(e=(2.0, 1.0))
    with pytest.raises(ParameterError, match="XMIN,XMAX"):
        Box.from_text("1,2,3")
    with pytest.raises(ParameterError, match="more than one turn"):
        Box.from_text("0,1,-1,1,-200,200")


def test_cli_verify_json_contract(capsys):
    code = main(["verify", "--samples", "2048", "--mc-cases", "3", "--mc-duration", "12", "--mc-dt", "0.002", "--json"])
    assert code == 0
    payload = json.loads(capsys.readouterr().out)
    assert payload["status"] == STATUS_COUNTEREXAMPLE
    ce = payload["composite"]["counterexample"]
    assert {"x", "y", "chi"} <= set(ce) and payload["composite"]["max_vdot"] > 0
    assert payload["manifold"]["max_vdot"] < 0
    assert payload["problem"]["params"] == {"k": 0.12, "eta": 1.0, "eps": 1.0, "alpha": 1.0, "mu": 1.0}
    assert payload["problem"]["wind_speed"] == 5.0 and payload["problem"]["wind_direction_deg"] == pytest.approx(30.0)
    assert payload["montecarlo"]["cases"] == 3
    assert {"numpy", "sympy", "casadi", "mpmath", "acvf_design"} <= set(payload["versions"])


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["verify", "--mu", "0"], "mu must be positive"),
        (["verify", "--box", "0,0,-1,1"], "zero width"),
        (["verify", "--box=-1,1,2,2"], "zero width"),
        (["verify", "--path", "__import__('os')"], "column"),
        (["verify", "--wind", "12,0"], "at or above the airspeed"),
    ],
)
def test_cli_verify_bad_input_is_one_line(capsys, argv, message):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("acvf: error:") and message in err and "\n" not in err


def test_v1_is_e_squared_on_explicit_paths_and_phi_squared_on_normalised_implicit_curves():
    """The raw implicit sine is the explicit path: the same V1 and the same sampled V1dot; a circle gets phi^2/2."""
    from acvf_design.codegen.load import load_program
    from acvf_design.paths import parse_path

    explicit = derive(PATH)
    raw = derive(parse_path("implicit: 10*sin(0.05*x) - y", error_mode="raw", guard_radius=0.0))
    assert explicit.lyapunov_function == raw.lyapunov_function == "e^2/2"
    assert derive("implicit: x**2 + y**2 - 2500").lyapunov_function == "phi^2/2"
    rng = np.random.default_rng(5)
    x, y, chi = rng.uniform(-150, 150, 200), rng.uniform(-40, 40, 200), rng.uniform(-math.pi, math.pi, 200)
    v_g = ground_speed(chi, 10.0, WX, WY)
    gains = {"k": 0.12, "eta": 1.0, "eps": 1.0, "alpha": 1.0, "mu": 1.0}
    a = load_program(explicit.analysis)(x, y, chi, v_g, **gains)
    b = load_program(raw.analysis)(x, y, chi, v_g, **gains)
    for key in ("v1dot_manifold", "vdot"):
        np.testing.assert_allclose(b[key], a[key], rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(a["vdot"], paper_vdot(x, y, chi), rtol=1e-9, atol=1e-9)


# ------------------------------------------------------------------------------------------
# the shared machinery: one Sobol sampler, the checks, the result objects
# ------------------------------------------------------------------------------------------


def test_sobol_read_in_chunks_is_the_sequence_read_at_once():
    from acvf_design.analysis.sobol import sobol_box, sobol_chunks

    bounds = [(-150.0, 150.0), (-40.0, 40.0), (-math.pi, math.pi)]
    whole = sobol_box(1000, bounds, seed=3)
    chunks = list(sobol_chunks(bounds, 1000, 64, seed=3))
    assert [len(c) for c in chunks] == [64] * 15 + [40]
    np.testing.assert_array_equal(np.vstack(chunks), whole)
    assert np.all((whole >= [b[0] for b in bounds]) & (whole <= [b[1] for b in bounds]))


def test_the_manifold_check_counts_the_same_on_kept_samples_as_on_all_of_them():
    """A check fed with keep = everything finds what it finds with no mask; a mask drops exactly the masked samples."""
    from acvf_design.analysis.verify.checks import CompositeCheck, ManifoldCheck

    rng = np.random.default_rng(1)
    rate, points = rng.normal(size=500), rng.normal(size=(500, 3))
    keep = rng.random(500) < 0.7
    free, masked, everything = ManifoldCheck(top=True, peak=True), ManifoldCheck(top=True, peak=True), ManifoldCheck(top=True, peak=True)
    free.update(rate, 0.0, points=points, record=lambda i: i)
    everything.update(rate, 0.0, keep=np.ones(500, dtype=bool), points=points, record=lambda i: i)
    masked.update(rate, 0.0, keep=keep, points=points, record=lambda i: i)
    a, b, c = free.finish(), everything.finish(), masked.finish()
    assert (a.violations, a.max_rate, a.peak_value, a.peak_record) == (b.violations, b.max_rate, b.peak_value, b.peak_record)
    assert c.violations == int(np.sum(keep & (rate > 0))) and c.checked == int(np.sum(keep))
    assert c.peak_value == c.max_rate == c.top_value == float(np.max(rate[keep]))
    composite = CompositeCheck(worst=3)
    bad = composite.update(rate, 0.5, points=points)
    assert composite.finish().violations == int(np.sum(rate > 0.5)) == int(np.sum(bad))
    np.testing.assert_array_equal(composite.finish().top_values, np.sort(rate)[::-1][:3])


def test_results_have_short_reprs_and_plot_without_touching_the_backend(default_result):
    import matplotlib
    import matplotlib.pyplot as plt

    backend = matplotlib.get_backend()
    text = repr(default_result)
    assert text.startswith("VerificationResult(") and "\n" not in text and len(text) < 300
    ax = default_result.plot()
    assert ax.get_xlabel() == "x (m)" and ax.get_xlim() == tuple(default_result.problem.box.x)
    curve = run("implicit: x**2 + y**2 - 2500", samples=512, keep_points=50)
    assert repr(curve).startswith("VerificationResult(") and "\n" not in repr(curve) and curve.is_curve
    assert len(curve.points["excluded"]) <= 50 and curve.plot().get_ylabel() == "y (m)"
    mc = monte_carlo(derive(PATH), {"mu": 1.0}, MODEL, Box(x=(-100.0, -50.0), e=(-5.0, 5.0)), n=2, duration=2.0, dt=1e-2)
    assert repr(mc).startswith("MonteCarloResult(") and mc.plot().get_xlabel() == "settling time (s)"
    assert matplotlib.get_backend() == backend
    plt.close("all")


def test_a_box_without_e_zero_runs_and_says_there_is_no_region(capsys):
    """An e-range that does not contain 0 (e.g. 5..40 m) is a valid box: no region level, no internal error."""
    code = main(["verify", "--box=-150,150,5,40", "--samples", "1024", "--mc-cases", "0", "--no-refine", "--json"])
    assert code == 0
    payload = json.loads(capsys.readouterr().out)
    assert payload["composite"]["region"]["c"] is None
    assert payload["composite"]["region"]["estimate"]["limited_by"] == "the box does not contain e = 0"
    assert "No sublevel set of V is certified" in payload["verdict"]


# ------------------------------------------------------------------------------------------
# the model's turn limits, bad input, and the verdict checked against the numbers
# ------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "model", [Model(10.0, 5.0, math.radians(30.0), a_max=2.0), Model(10.0, 5.0, math.radians(30.0), bank_limit=math.radians(5.0))]
)
def test_verify_flies_the_models_course_rate_like_the_simulator(model):
    """With a_max or a bank limit, dchi~/dt in verify is the simulator's realised chi_dot minus chi_d_dot, not the command's."""
    from acvf_design.analysis.verify.evaluate import PathEvaluator
    from acvf_design.sim.loop import ClosedLoop

    derivation = derive(PATH)
    params = derivation.analysis.resolve({})
    evaluator = PathEvaluator(derivation, params, model, "numpy")
    free = PathEvaluator(derivation, params, Model(), "numpy")
    loop = ClosedLoop(derivation, model, {}, scalar=True)
    rng = np.random.default_rng(4)
    clipped = 0
    for x, e, chi in zip(rng.uniform(-150, 150, 25), rng.uniform(-40, 40, 25), rng.uniform(-math.pi, math.pi, 25), strict=True):
        got = evaluator.point(x, e, chi)
        _, terms = loop.rhs(x, got["y"], chi)
        assert got["chi_tilde_dot"] == pytest.approx(terms["chi_dot"] - terms["chi_d_dot"], rel=1e-9, abs=1e-12)
        assert got["vdot"] == pytest.approx(got["e"] * got["e_dot"] + got["chi_tilde"] * got["chi_tilde_dot"], rel=1e-9, abs=1e-9)
        clipped += abs(got["chi_tilde_dot"] - free.point(x, e, chi)["chi_tilde_dot"]) > 1e-9
    assert clipped > 0  # the limit binds somewhere, so the check is not vacuous
    result = run(PATH, model=model, samples=1024, refine=False, certify=False, run_duration=0).to_dict()
    assert result["reaching"]["field_proof"]["status"] == "not_attempted" and result["cascade"]["status"] == "not_attempted"
    reaching = result["reaching"]
    if reaching["status"] == STATUS_COUNTEREXAMPLE:
        assert f"by up to {reaching['max_abs_residual_sampled']:.3g} rad/s over {reaching['samples']} samples" in result["verdict"]
    else:
        assert f"no violation in {reaching['samples']} samples" in result["verdict"]
    assert "Convergence (the cascade argument): not proven here; it needs the reaching identity" in result["verdict"]
    assert result["problem"]["a_max"] == model.a_max


def test_a_roll_lag_with_a_max_and_a_baseline_law_are_refused():
    with pytest.raises(ParameterError, match="roll lag or a_max, not both"):
        run(PATH, model=Model(10.0, 5.0, 0.5, a_max=5.0, roll_tau=0.3), samples=64)
    with pytest.raises(ParameterError, match="'nelson' is not one of them"):
        run(PATH, "nelson", samples=64)


def test_the_sample_budget_is_stated_and_can_be_raised():
    with pytest.raises(ParameterError, match=r"samples: 1e\+11 exceeds the limit .*raise max_samples \(--max-samples\)"):
        run(PATH, samples=10**11)
    with pytest.raises(ParameterError, match="exceeds the limit 100"):
        run(PATH, samples=128, max_samples=100)
    assert run(PATH, samples=128, max_samples=128, refine=False, certify=False, run_duration=0).composite.samples == 128


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["verify", "--law", "nelson"], "'nelson' is not one of them"),
        (["verify", "--samples", "100000000000"], "exceeds the limit"),
        (["verify", "--roll-tau", "0.5", "--a-max", "5"], "roll lag or a_max, not both"),
    ],
)
def test_cli_verify_refuses_in_one_line(capsys, argv, message):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("acvf: error:") and message in err and "\n" not in err


def test_cli_verify_out_folder_is_refused_and_counterexample_can_fail_the_run(tmp_path, capsys):
    assert main(["verify", "--out", str(tmp_path), "--samples", "64"]) == 2
    assert "is a folder" in capsys.readouterr().err
    out = tmp_path / "v.json"
    quick = ["verify", "--samples", "1024", "--mc-cases", "0", "--no-refine", "--out", str(out), "--json"]
    assert main(quick) == 0
    payload = json.loads(capsys.readouterr().out)
    assert payload["statuses"]["composite"] == STATUS_COUNTEREXAMPLE and json.loads(out.read_text())["status"] == payload["status"]
    assert main([*quick, "--fail-on-counterexample"]) == 1
    capsys.readouterr()
    # no check finds a counterexample (mu above the local threshold, a small e range): the flag does not fail the run
    calm = ["verify", "--samples", "1024", "--mc-cases", "0", "--box=-150,150,-1,1", "--mu", "60", "--fail-on-counterexample", "--json"]
    assert main(calm) == 0
    assert STATUS_COUNTEREXAMPLE not in json.loads(capsys.readouterr().out)["statuses"].values()


def test_statuses_are_enum_values_and_the_verdict_states_what_was_computed(default_result):
    from acvf_design.analysis.verify import STATUSES

    r = default_result.to_dict()
    assert set(r["statuses"].values()) <= set(STATUSES) and r["status"] == r["statuses"]["composite"]
    for section in ("composite", "manifold", "reaching", "cascade"):
        assert r[section]["status"] in STATUSES and not any(ch.isdigit() for ch in r[section]["status"])
    verdict = default_result.verdict
    c = r["composite"]
    ce, w, run = c["counterexample"], c["any_mu"], c["run_from_counterexample"]
    # Theorem 1: the proof's step, not the theorem, with the numbers of this run
    assert "The step Vdot < 0 of Theorem 1's proof fails" in verdict and "does not hold" not in verdict
    assert f"Vdot = {ce['vdot']:.6g} > 0" in verdict and f"{c['violations']} of {c['samples']} samples" in verdict
    assert ("its sign proven with interval arithmetic" in verdict) == ce["proven_by_interval_arithmetic"]
    # for every mu: the threshold is mu eta pi/(v_a - v_w), and the witness is positive in interval arithmetic
    assert w["e_threshold_m"] == pytest.approx(1.0 * 1.0 * math.pi / 5.0) and w["vdot_interval"][0] > 0
    assert f"= {w['e_threshold_m']:.4g} m for mu = 1" in verdict
    # the run from the counterexample: settled or not, as computed; V rising first as computed
    assert run["v_rises_first"] == (run["v_max"] > run["v_start"]) and run["settled"]
    assert f"settles (|e| <= 0.2 m) at t = {run['settling_time_s']:.3g} s" in verdict and "not refuted" in verdict
    independent = verify_run_settles(ce)
    assert independent == pytest.approx(run["settling_time_s"], abs=0.05)
    # Proposition 1 names its proof and scope; the cascade states its computed constants
    assert "Proposition 1: proven symbolically" in verdict and r["manifold"]["scope"] in verdict
    cas = r["cascade"]
    assert cas["status"] == STATUS_CERTIFIED and f"c = {cas['iss_constant_per_rad']:.4g} /rad" in verdict
    # c = L/(v_a - v_w), L = v_a + v_w + v_w (1 + v_w/sqrt(v_a^2 - v_w^2)), computed here independently
    lip = 15.0 + 5.0 * (1 + 5.0 / math.sqrt(75.0))
    assert cas["iss_constant_per_rad"] == pytest.approx(lip / 5.0, rel=1e-12) and cas["iss_constant_per_rad"] >= lip / 5.0
    assert cas["time_to_boundary_layer_s"] == pytest.approx(math.pi - 1.0, rel=1e-12)
    assert cas["time_to_iss_region_s"] == pytest.approx(math.pi - 1.0 + math.log(lip / 5.0), rel=1e-9)
    assert "No sublevel set of V is certified" in verdict and c["region"]["c"] is None
    assert f"only for mu > {c['local_mu_threshold']:.4g}" in verdict and "mu = 1 is below it" in verdict
    assert "Reaching condition: proven (symbolic (along the closed-loop vector field))" in verdict
    assert f"within {cas['time_to_boundary_layer_s']:.4g} s" in verdict and f"from t = {cas['time_to_iss_region_s']:.4g} s on" in verdict


def test_the_result_has_one_typed_result_per_claim_and_its_json_keeps_the_keys(default_result):
    from acvf_design.analysis.verify import CascadeClaim, CompositeClaim, ManifoldClaim, ReachingClaim, RegionEstimate

    r = default_result
    assert isinstance(r.composite, CompositeClaim) and isinstance(r.manifold, ManifoldClaim) and isinstance(r.reaching, ReachingClaim)
    assert isinstance(r.cascade, CascadeClaim) and isinstance(r.composite.region, RegionEstimate) and not r.is_curve
    assert r.composite.run_from_counterexample is not None and r.composite.run_from_counterexample.settled
    assert r.composite.any_mu is not None and r.composite.any_mu.proven_by_interval_arithmetic
    d = r.to_dict()
    assert list(d) == ["status", "statuses", "verdict", "problem", "sampling", "composite", "manifold", "reaching", "cascade"] + [
        "montecarlo",
        "timing_s",
        "versions",
    ]
    assert {"proof", "worst_samples", "region", "any_mu", "run_from_counterexample", "local_mu_threshold"} <= set(d["composite"])
    assert "samples_checked" not in d["composite"] and "lyapunov_function" not in d["manifold"] and "kind" not in d["problem"]
    assert d["composite"]["run_from_counterexample"]["settled"] is True and d["cascade"]["status"] == STATUS_CERTIFIED
    assert "reason" not in d["cascade"] and {"a_max", "bank_limit_deg", "course_rate"} <= set(d["problem"])
    json.dumps(d, allow_nan=False)
    curve = run("implicit: x**2 + y**2 - 2500", samples=256).to_dict()
    assert list(curve) == ["status", "statuses", "verdict", "problem", "sampling", "manifold", "manifold_e2", "composite", "reaching"] + [
        "guards",
        "timing_s",
        "versions",
    ]
    assert {"samples_checked", "lyapunov_function", "rate", "samples_on_curve", "violation_region"} <= set(curve["manifold"])
    assert not {"proof", "certificate", "symbolic_proof", "e_min"} & set(curve["manifold"])
    assert set(curve["reaching"]) == {"claim", "status", "samples_checked", "max_abs_residual_sampled"}
    assert {"kind", "direction"} <= set(curve["problem"]) and "a_max" not in curve["problem"]


def test_settings_a_chart_does_not_use_are_refused_not_ignored():
    import inspect

    from acvf_design.analysis.verify import CurveBox

    with pytest.raises(ParameterError, match="on an implicit or parametric curve montecarlo_cases does not apply"):
        run("implicit: x**2 + y**2 - 2500", samples=64, montecarlo_cases=4)
    with pytest.raises(ParameterError, match="on an explicit path keep_points does not apply"):
        run(PATH, samples=64, keep_points=10)
    with pytest.raises(ParameterError, match="pass a Box"):
        verify(PATH, box=CurveBox((-1.0, 1.0), (-1.0, 1.0)))
    with pytest.raises(ParameterError, match="montecarlo_cases must be 0 or more"):
        VerifyOptions(montecarlo_cases=-1)
    assert len(inspect.signature(verify).parameters) <= 12
    assert VerifyOptions().chunk_for(curve=False) == 2**16 and VerifyOptions().chunk_for(curve=True) == 2**13


def verify_run_settles(ce):
    """The settling time of a run from the counterexample, flown here with a finer step than verify's."""
    from acvf_design.sim.simulate import simulate

    run = simulate(PATH, start=(ce["x"], ce["y"], ce["chi"]), model=MODEL, duration=30.0, dt=2e-3)
    return run.metrics.settling_time_s


@pytest.mark.parametrize(("path", "message"), [("1/(x+50)", "x = -50"), ("log(x - 100)", "undefined"), ("tan(0.05*x)", "x = ")])
def test_a_path_undefined_in_the_box_is_refused_before_sampling(path, message):
    with pytest.raises(PathDomainError, match=message):
        run(path, samples=64, refine=False, certify=False)


def test_the_curve_verdict_states_the_computed_counts():
    result = run("implicit: x**2/6400 + y**2/1600 - 1", samples=1024)
    d = result.to_dict()
    m, c, r = d["manifold"], d["composite"], d["reaching"]
    assert d["status"] == c["status"] == d["statuses"]["composite"]
    if m["violations"]:
        assert f"at {m['violations']} of {m['samples_checked']} samples" in result.verdict
    else:
        assert f"no violation in {m['samples_checked']} samples" in result.verdict
    if c["violations"]:
        assert (
            f"({c['violations']} of {c['samples_checked']} samples)" in result.verdict and "does not refute convergence" in result.verdict
        )
    assert f"over {r['samples_checked']} samples" in result.verdict and f"{r['max_abs_residual_sampled']:.3g} rad/s" in result.verdict


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["verify", "--box=-1e308,1e308,-40,40"], "reaches beyond"),
        (["verify", "--box=-150,150,-1e300,1e300"], "reaches beyond"),
        (["verify", "--mc-dt", "0"], "must be positive"),
        (["verify", "--mc-cases", "1000000000"], "use fewer --mc-cases"),
    ],
)
def test_cli_verify_refuses_huge_boxes_and_unbounded_monte_carlo(capsys, argv, message):
    assert main([*argv, "--samples", "256"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("acvf: error:") and message in err and "\n" not in err
