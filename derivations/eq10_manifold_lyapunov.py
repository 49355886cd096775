"""Eqs. (8)-(11), Proposition 1: V1 = e^2/2 on the manifold chi = chi_d gives (10), V1_dot < 0 for e != 0.

Substitutes (7) into (9) on each branch, checks (10) as printed, its sign, and the package's
``v1dot_manifold`` against (10) on the paper's paths; then states what Proposition 1 assumes.

Run ``python derivations/eq10_manifold_lyapunov.py``.
"""

from __future__ import annotations

import math
import sys

import numpy as np
import sympy as sp
from _common import HOLDS, LOOSE, PAPER_AIRSPEED, PAPER_GAINS, PAPER_PATHS, PAPER_WIND, Finding, chi_t, is_zero, k, run, v_g

from acvf_design.codegen.load import load_program
from acvf_design.laws.derive import derive
from acvf_design.sim.model import Model, ground_speed

e_pos = sp.Symbol("e", positive=True)


def paper_eq10(e_value: sp.Expr) -> sp.Expr:
    """(10) as printed: -|e| v_g (1 - exp(-k|e|)) / cos chi_t."""
    return -sp.Abs(e_value) * v_g * (1 - sp.exp(-k * sp.Abs(e_value))) / sp.cos(chi_t)


def v1dot_on_manifold(e_value: sp.Expr, branch: str) -> sp.Expr:
    """(9) with chi = chi_d from the given branch of (7)."""
    if branch == "above":
        chi_d = chi_t + sp.pi / 2 - sp.acos(1 - sp.exp(-k * e_value))
    else:
        chi_d = chi_t - sp.pi / 2 + sp.acos(1 - sp.exp(k * e_value))
    return e_value * v_g * sp.sin(chi_t - chi_d) / sp.cos(chi_t)


def check_eq10_both_branches() -> Finding:
    """(9) with (7) substituted equals (10) for e > 0 and for e < 0 (and is 0 at e = 0)."""
    assert is_zero(v1dot_on_manifold(e_pos, "above") - paper_eq10(e_pos))
    assert is_zero(v1dot_on_manifold(-e_pos, "below") - paper_eq10(-e_pos))
    assert v1dot_on_manifold(sp.Integer(0), "below") == 0
    return Finding(HOLDS, "sin(chi_t - chi_d) = -(1 - exp(-ke)) for e > 0 and +(1 - exp(ke)) for e <= 0, so (9) reduces to (10) as printed")


def check_sign() -> Finding:
    """Every factor of (10) has a fixed sign: V1_dot < 0 for e != 0 when v_g > 0 and |chi_t| < pi/2."""
    c = sp.Symbol("c", positive=True)  # cos chi_t > 0 for chi_t in (-pi/2, pi/2)
    u, s = sp.Symbol("u", positive=True), sp.Symbol("s", real=True)
    # 1 - exp(-u) is the integral over (0, u) of exp(-s) > 0, hence positive for u = k|e| > 0.
    assert sp.exp(-s).is_positive
    assert sp.simplify(sp.integrate(sp.exp(-s), (s, 0, u)) - (1 - sp.exp(-u))) == 0
    expr = paper_eq10(e_pos).subs(sp.cos(chi_t), c)
    assert sp.limit(expr / e_pos**2, e_pos, 0) == -k * v_g / c  # V1_dot ~ -(k v_g / cos chi_t) e^2 near the path
    return Finding(
        HOLDS,
        "V1_dot = -|e| v_g (1 - exp(-k|e|))/cos(chi_t) < 0 for e != 0 (and ~ -(k v_g/cos chi_t) e^2 near e = 0, "
        "so the convergence on the manifold is exponential near the path, not finite-time)",
    )


def check_package_matches_eq10() -> Finding:
    """The package's v1dot_manifold equals (10) on the paper's paths, with v_g taken along chi_d."""
    rng = np.random.default_rng(6)
    model = Model.from_degrees(PAPER_AIRSPEED, *PAPER_WIND)
    wx, wy = model.wind
    for text in PAPER_PATHS:
        derivation = derive(text)
        analysis = load_program(derivation.analysis)
        guidance = load_program(derivation.program)
        xs = rng.uniform(-150, 150, 200)
        es = np.concatenate([rng.normal(0, 30, 198), [0.0, 1e4]])
        f_x = guidance(xs, 0.0, 0.0, 1.0, **PAPER_GAINS)["e"]  # e at y = 0 is f(x)
        ys = f_x - es
        chi_d = guidance(xs, ys, 0.0, 1.0, **PAPER_GAINS)["chi_d"]
        vg_d = ground_speed(chi_d, model.airspeed, wx, wy)
        out = analysis(xs, ys, chi_d, vg_d, **PAPER_GAINS, mu=1.0)
        terms = guidance(xs, ys, chi_d, vg_d, **PAPER_GAINS)
        e_now = out["e"]
        expected = -np.abs(e_now) * vg_d * (-np.expm1(-PAPER_GAINS["k"] * np.abs(e_now))) / np.cos(terms["chi_t"])
        assert np.all(np.isfinite(out["v1dot_manifold"]))
        assert np.allclose(out["v1dot_manifold"], expected, rtol=1e-9, atol=1e-9), text
        assert np.all(out["v1dot_manifold"][np.abs(e_now) > 0] < 0)
    return Finding(HOLDS, "acvf_design's v1dot_manifold equals (10) at 200 states per paper path (incl. e = 0 and e = 1e4)")


def check_proposition_assumptions() -> Finding:
    """What Proposition 1 proves: convergence of e for the reduced system chi = chi_d, with v_g > 0."""
    model = Model.from_degrees(PAPER_AIRSPEED, *PAPER_WIND)
    wx, wy = model.wind
    chis = np.linspace(-math.pi, math.pi, 3601)
    speeds = ground_speed(chis, model.airspeed, wx, wy)
    # v_g >= v_a - v_w > 0 for every course when the wind is slower than the air: the sign argument needs it.
    assert speeds.min() >= model.airspeed - model.wind_speed - 1e-9
    return Finding(
        LOOSE,
        "Proposition 1 holds for the reduced dynamics only: it assumes chi = chi_d at all times (not a closed-loop "
        "statement) and needs v_g > 0 along chi_d, i.e. wind slower than airspeed (then v_g >= v_a - v_w "
        f"= {model.airspeed - model.wind_speed:g} m/s), which the paper does not state",
    )


CHECKS = (check_eq10_both_branches, check_sign, check_package_matches_eq10, check_proposition_assumptions)


def main() -> int:
    """Print the findings on eq. (10); non-zero if any check fails."""
    return run("Eqs. (8)-(11), Proposition 1: V1 on the sliding manifold", CHECKS)


if __name__ == "__main__":
    sys.exit(main())
