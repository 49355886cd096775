"""The symbolic derivation: its terms against independent derivations, and chi_d_dot against a simulated trajectory."""

from __future__ import annotations

import hashlib
import math
from functools import cache

import numpy as np
import pytest
import sympy as sp

from acvf_design import symbols as sym
from acvf_design.codegen.load import load_function, load_program
from acvf_design.errors import ParameterError
from acvf_design.geometry.level_set import Geometry
from acvf_design.laws import REQUIRED_OUTPUTS, get_law
from acvf_design.laws.derive import Derivation, derive
from acvf_design.paths import parse_path
from acvf_design.paths.language import real_derivative
from acvf_design.sim.model import Model, ground_speed
from acvf_design.sim.simulate import simulate

PAPER_PATHS = ("0.008*x**2", "0.0005*x**3 - 0.05*x**2 + 0.5*x", "10*sin(0.05*x)")
MORE_PATHS = ("8*sin(0.04*x) + 3*cos(0.11*x + 1)", "25*tanh(0.03*x)", "abs(x) + 0.01*x**2", "sqrt(1 + 0.01*x**2)")
GAINS = {"k": 0.12, "eta": 1.0, "eps": 1.0, "alpha": 1.0}


@cache
def derivation(text: str, law: str = "proposed") -> Derivation:
    return derive(text, law)


def _states(text: str, n: int, seed: int) -> tuple[np.ndarray, ...]:
    rng = np.random.default_rng(seed)
    xs = rng.uniform(-150, 150, n)
    f_x = np.asarray(load_program(derivation(text).program)(xs, 0.0, 0.0, 1.0, **GAINS)["e"])
    ys = f_x - np.concatenate([[0.0, 1e4, -1e4], rng.normal(0, 40, n - 3)])
    return xs, ys, rng.uniform(-math.pi, math.pi, n), rng.uniform(2, 15, n)


def test_terms_and_equation_numbers() -> None:
    d = derivation(PAPER_PATHS[0])
    keys = [t.key for t in d.terms]
    expected = [
        "e",
        "e_dot",
        "chi_t",
        "chi_t_dot",
        "chi_d",
        "ddelta_de",
        "chi_d_dot",
        "chi_tilde",
        "chi_c_sign",
        "chi_c",
        "v1dot_manifold",
        "vdot",
    ]
    assert set(expected) <= set(keys)
    numbers = {t.key: t.equation for t in d.terms}
    assert numbers["e"] == "4" and numbers["e_dot"] == "6" and numbers["chi_t"] == "5" and numbers["chi_d"] == "7"
    assert numbers["chi_d_dot"] == "13" and numbers["chi_c_sign"] == "16" and numbers["chi_c"] == "19"
    assert numbers["v1dot_manifold"] == "10" and numbers["vdot"] == "23"
    assert d.program.outputs[: len(REQUIRED_OUTPUTS)] == REQUIRED_OUTPUTS
    assert sp.simplify(d.term("e").expr - (sp.Float(0.008) * sym.x**2 - sym.y)) == 0
    assert sp.simplify(d.term("chi_t").expr - sp.atan(sp.Float(0.016) * sym.x)) == 0


def test_markdown_has_every_term_in_latex() -> None:
    d = derivation(PAPER_PATHS[2])
    text = d.markdown()
    assert text.startswith("# Derivation: `proposed` on `10*sin(0.05*x)`")
    for term in d.terms:
        assert f"{term.latex_name} = {sp.latex(term.expr)}" in text, term.key
    assert text.count("$$") % 2 == 0 and "eq. (19)" in text and "eq. (13)" in text


@pytest.mark.parametrize("text", PAPER_PATHS + MORE_PATHS)
def test_error_map_equals_chain_rule(text: str) -> None:
    geom = Geometry(parse_path(text))
    f = parse_path(text).expr
    chain = sp.diff(f, sym.x) * sym.v_g * sp.cos(sym.chi) - sym.v_g * sp.sin(sym.chi)
    chain = chain.replace(sp.DiracDelta, lambda *a: sp.Integer(0))
    xs, ys, chis, speeds = _states(text, 50, seed=1)
    closed = load_function({"e_dot": geom.e_dot, "chi_t_dot": geom.chi_t_dot}, sym.STATE_INPUTS)(xs, ys, chis, speeds)
    reference = load_function({"e_dot": chain, "chi_t_dot": geom.chi_t_dot_chain}, sym.STATE_INPUTS)(xs, ys, chis, speeds)
    for key in ("e_dot", "chi_t_dot"):
        assert np.allclose(closed[key], reference[key], rtol=1e-10, atol=1e-12), key


@pytest.mark.parametrize("sign", [1, -1])
def test_slope_is_the_derivative_of_the_profile(sign: int) -> None:
    """ddelta_de (stable form) equals d delta / de on each side of e = 0, and k at e = 0."""
    law = get_law("proposed")
    e = sp.Symbol("e", real=True)
    delta, slope = law.profile(e)
    e_side = sp.Symbol("a", positive=True) * sign
    exact = real_derivative(delta, e).subs(e, e_side)
    k = law.param_symbol("k")
    fn = load_function({"exact": exact, "slope": slope.subs(e, e_side)}, (sp.Symbol("a", positive=True),), law.params[:1])
    out = fn(np.logspace(-8, 2, 40), k=0.12)
    assert np.allclose(out["exact"], out["slope"], rtol=1e-9, atol=0)
    # SymPy's own derivative is the paper's 0/0-prone form: not finite far from the path, where the stable one is.
    far = fn(np.array([1e3, 1e4]), k=0.12)
    assert not np.any(np.isfinite(far["exact"])) and np.all(np.isfinite(far["slope"])) and np.all(far["slope"] >= 0)
    assert slope.subs(e, 0).subs(k, 0.12) == pytest.approx(0.12)


@pytest.mark.parametrize("law", ["proposed", "proposed-sign"])
@pytest.mark.parametrize("text", PAPER_PATHS + MORE_PATHS[:2])
def test_closed_loop_course_error_rate(law: str, text: str) -> None:
    """Under the law, chi_tilde_dot = -eta sat(chi_tilde/eps) (or -eta sign) and V_dot = e e_dot - mu eta chi_tilde sat."""
    d = derivation(text, law)
    xs, ys, chis, speeds = _states(text, 200, seed=2)
    gains = {"k": 0.2, "eta": 1.3, "alpha": 0.6} | ({"eps": 0.4} if law == "proposed" else {})
    out = load_program(d.analysis)(xs, ys, chis, speeds, **gains, mu=0.7)
    switch = np.clip(out["chi_tilde"] / 0.4, -1, 1) if law == "proposed" else np.sign(out["chi_tilde"])
    assert np.allclose(out["chi_tilde_dot"], -1.3 * switch, rtol=1e-9, atol=1e-9)
    assert np.allclose(out["vdot"], out["e"] * out["e_dot"] - 0.7 * 1.3 * out["chi_tilde"] * switch, rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("text", PAPER_PATHS)
def test_manifold_lyapunov_is_negative(text: str) -> None:
    """On chi = chi_d (with v_g along chi_d), v1dot_manifold = -|e| v_g (1 - exp(-k|e|))/cos chi_t < 0 for e != 0."""
    d = derivation(text)
    xs, ys, _, _ = _states(text, 300, seed=3)
    chi_d = load_program(d.program)(xs, ys, 0.0, 1.0, **GAINS)["chi_d"]
    model = Model.from_degrees(10, 5, 30)
    speeds = ground_speed(chi_d, model.airspeed, *model.wind)
    out = load_program(d.analysis)(xs, ys, chi_d, speeds, **GAINS, mu=1.0)
    nonzero = np.abs(out["e"]) > 0
    assert np.all(out["v1dot_manifold"][nonzero] < 0) and np.all(out["v1dot_manifold"][~nonzero] == 0)


def _finite_difference_error(result, rate: np.ndarray) -> float:
    t, chi_d = result.history["t"], result.history["chi_d"]
    central = (chi_d[2:] - chi_d[:-2]) / (t[2:] - t[:-2])
    return float(np.max(np.abs(central - rate[1:-1]) / (1.0 + np.abs(rate[1:-1]))))


@pytest.mark.parametrize(
    ("text", "start"),
    [
        ("10*sin(0.05*x)", (-100.0, -20.0, math.radians(90.0))),  # Table I start
        ("0.008*x**2", (-100.0, 125.0, 0.0)),  # Fig. 3 case 2
        ("0.0005*x**3 - 0.05*x**2 + 0.5*x", (0.0, -50.0, math.radians(90.0))),  # Fig. 4 case 1
    ],
)
def test_chi_d_dot_matches_finite_differences_along_a_trajectory(text: str, start: tuple[float, float, float]) -> None:
    """chi_d_dot of (13) at the recorded states equals the central difference of the recorded chi_d."""
    result = simulate(text, "proposed", start, Model.from_degrees(10, 5, 30), duration=6.0, dt=1e-3)
    h = result.history
    assert np.any(np.diff(np.sign(h["e"])) != 0) or abs(h["e"][-1]) < abs(h["e"][0])  # the run approaches (or crosses) the path
    d = derivation(text)
    rate = np.asarray(load_program(d.program)(h["x"], h["y"], h["chi"], h["v_g"], **GAINS)["chi_d_dot"])
    assert _finite_difference_error(result, rate) < 1e-5
    # The test can tell a wrong rate: e_dot taken at chi_d instead of the actual chi (the manifold form) is far off.
    terms = load_program(d.program)(h["x"], h["y"], h["chi"], h["v_g"], **GAINS)
    wrong = terms["chi_t_dot"] + terms["ddelta_de"] * h["v_g"] * np.sin(terms["chi_t"] - terms["chi_d"]) / np.cos(terms["chi_t"])
    assert _finite_difference_error(result, np.asarray(wrong)) > 1e-3


def test_unknown_law_and_parameters_are_refused() -> None:
    with pytest.raises(ParameterError, match="known laws: .*proposed"):
        derive(PAPER_PATHS[0], "no-such-law")
    program = derivation(PAPER_PATHS[0]).program
    with pytest.raises(ParameterError, match="unknown parameter"):
        program.resolve({"kk": 1.0})
    with pytest.raises(ParameterError, match="k must be positive"):
        program.resolve({"k": -1.0})
    with pytest.raises(ParameterError, match="finite"):
        program.resolve({"eta": float("nan")})
    assert program.resolve({"k": 0.3}) == {"k": 0.3, "eta": 1.0, "eps": 1.0, "alpha": 1.0}


def test_derive_accepts_a_spec_and_a_law_object() -> None:
    spec = parse_path("25*tanh(0.03*x)")
    d = derive(spec, get_law("proposed-sign"))
    assert d.spec is spec and d.law.name == "proposed-sign" and "eps" not in d.program.param_names
    assert d.term("chi_c").equation == "16"


def _fresh_derive_state(tmp_path, monkeypatch):
    from acvf_design.laws import derive as derive_module

    monkeypatch.setenv("ACVF_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(derive_module, "_DERIVED", {})
    return derive_module


@pytest.mark.parametrize("law", ["proposed", "npfg"])
def test_a_derivation_from_the_disk_cache_equals_a_fresh_one(tmp_path, monkeypatch, law):
    from acvf_design.codegen.python import numpy_source
    from acvf_design.geometry import geometry

    derive_module = _fresh_derive_state(tmp_path, monkeypatch)
    text = "10*sin(0.05*x)"
    reference = get_law(law).program(geometry(parse_path(text)))
    first = derive(text, law)
    assert list((tmp_path / "programs").glob("*.json")), "the program was not stored"
    monkeypatch.setattr(derive_module, "_DERIVED", {})
    second = derive(text, law)
    assert second is not first
    for got in (first.program, second.program):
        assert got == reference
        assert [sp.srepr(e) for _, e in got.steps] == [sp.srepr(e) for _, e in reference.steps]
        assert got.params == reference.params and got.header == reference.header
    assert first.terms == second.terms
    assert numpy_source(second.program) == numpy_source(reference)


def test_corrupted_or_stale_program_entries_are_derived_again(tmp_path, monkeypatch):
    derive_module = _fresh_derive_state(tmp_path, monkeypatch)
    text = "0.008*x**2"
    reference = derive(text, "nelson").program
    (entry,) = (tmp_path / "programs").glob("*.json")
    good = entry.read_text()
    checksum, body = good.split("\n", 1)
    tampered = [
        "not a cache entry",
        good[: len(good) // 2],
        checksum + "\n" + body.replace('"nelson', '"NELSON', 1),  # content changed, checksum not
    ]
    stale = body.replace('"key":"', '"key":"0', 1)
    tampered.append(hashlib.sha256(stale.encode()).hexdigest() + "\n" + stale)  # valid checksum, another key
    for text_on_disk in tampered:
        entry.write_text(text_on_disk)
        monkeypatch.setattr(derive_module, "_DERIVED", {})
        assert derive(text, "nelson").program == reference
        assert entry.read_text() == good  # rewritten


def test_derivations_are_kept_per_process_by_path_law_and_path_parameters():
    a = derive("A*sin(0.05*x)", "nelson", path_params={"A": 10.0})
    assert derive("A*sin(0.05*x)", "nelson", path_params={"A": 10.0}) is a
    b = derive("A*sin(0.05*x)", "nelson", path_params={"A": 12.0})
    assert b is not a and b.spec.family_params() != a.spec.family_params()


def test_closest_point_min_max_are_the_ones_sympy_would_build():
    """The solver's Min/Max are built unevaluated (SymPy's pairwise comparison of them costs seconds): the same expressions."""
    from acvf_design.geometry import geometry
    from acvf_design.laws import closest

    geo = geometry(parse_path("0.008*x**2"))
    lazy = closest.closest_point(geo, n_steps=2, scan=3)
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(closest, "lazy_min", sp.Min)
        mp.setattr(closest, "lazy_max", sp.Max)
        evaluated = closest.closest_point(geo, n_steps=2, scan=3)
    assert [sp.srepr(e) for _, e in lazy.steps] == [sp.srepr(e) for _, e in evaluated.steps]
    assert any(isinstance(e, sp.Min) for _, e in lazy.steps) and any(e.has(sp.Max) for _, e in lazy.steps)
    # the lazy forms still evaluate to the clipped value
    assert closest.clip(sp.Float(5.0), sp.Integer(-1), sp.Integer(1)).doit() == 1


def test_equal_specs_are_derived_once_and_each_keeps_its_own_spec(tmp_path, monkeypatch):
    derive_module = _fresh_derive_state(tmp_path, monkeypatch)
    calls = []
    law = get_law("l1")
    original = type(law).program
    monkeypatch.setattr(type(law), "program", lambda self, geo: calls.append(geo) or original(self, geo))
    text = "parametric: 80*cos(t), 40*sin(t); t in [0, 2*pi]"
    first_spec, second_spec = parse_path(text), parse_path(text)
    first, second = derive(first_spec, "l1"), derive(second_spec, "l1")
    assert len(calls) == 1 and second.program is first.program and second.terms == first.terms
    assert first.spec is first_spec and second.spec is second_spec and second.geometry.spec is second_spec
    assert derive(parse_path(text, direction="cw"), "l1").program != first.program and len(calls) == 2
    # a new process (an empty memo) reads the program from disk: no symbolic work
    monkeypatch.setattr(derive_module, "_DERIVED", {})
    third = derive(parse_path(text), "l1")
    assert len(calls) == 2 and third.program == first.program
    assert [sp.srepr(e) for _, e in third.program.steps] == [sp.srepr(e) for _, e in first.program.steps]


def test_spec_fingerprint_covers_content_and_refuses_foreign_traces():
    import dataclasses

    from acvf_design.laws.program_cache import spec_fingerprint
    from acvf_design.paths import trace_implicit

    circle = "implicit: x**2 + y**2 - 2500"
    assert spec_fingerprint(parse_path(circle)) == spec_fingerprint(parse_path(circle))
    assert spec_fingerprint(parse_path(circle)) != spec_fingerprint(parse_path(circle, direction="cw"))
    assert spec_fingerprint(parse_path(circle)) != spec_fingerprint(parse_path(circle, guard_radius=3.0))
    assert spec_fingerprint(parse_path("A*sin(0.05*x)", path_params={"A": 10.0})) != spec_fingerprint(
        parse_path("A*sin(0.05*x)", path_params={"A": 12.0})
    )
    spec = parse_path(circle)
    foreign = dataclasses.replace(spec, trace=trace_implicit(spec.phi, (-70.0, 70.0, -70.0, 70.0)))
    assert spec_fingerprint(foreign) is None
    assert derive(foreign, "proposed").spec is foreign  # derived without the caches, still derived


def test_the_store_check_agrees_with_the_srepr_round_trip():
    """The cheap check before a tree is stored (decode, encode again) gives the srepr comparison's verdict, both ways."""
    from acvf_design.codegen import expr_store

    def srepr_verdict(encoder, expr, root):
        try:
            nodes = expr_store.decode(encoder.data())
        except expr_store.StoreError:
            return False
        return sp.srepr(nodes[root]) == sp.srepr(expr) and type(nodes[root]) is type(expr)

    x = sym.x
    for expr, stored in [
        (sp.Min(x, 2 * x, evaluate=False), True),
        (sp.Piecewise((x, x > 0), (-x, True)), True),
        (sp.sin(x) ** 2 + sp.Rational(3, 7) * sp.exp(-x) - sp.Symbol("w", positive=True), True),
        (sp.Function("f")(x) + 1, False),
    ]:
        encoder = expr_store.Encoder()
        roots = [encoder.add(expr)]
        assert srepr_verdict(encoder, expr, roots[0]) is stored
        assert expr_store.rebuilds_exactly(encoder, roots) is stored
        assert expr_store.round_trips(encoder, [expr], roots) is stored
