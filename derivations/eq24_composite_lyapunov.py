"""Eqs. (21)-(24) and Theorem 1: the composite V = e^2/2 + mu chi_tilde^2/2 under the command (19).

Checks the first line of (24), both of its cases, and the step of the proof that takes e e_dot < 0
from Proposition 1 when chi != chi_d. Findings:

* the first line V_dot = e e_dot - mu eta sat(chi_tilde/eps) chi_tilde holds;
* the case |chi_tilde| < eps, e e_dot - (mu eta/eps) chi_tilde^2, holds;
* the case |chi_tilde| >= eps is printed as e e_dot - (mu eta/eps)|chi_tilde|; it is
  e e_dot - mu eta |chi_tilde| (sat = sign there). The two agree only for eps = 1, the paper's value;
* e e_dot < 0 does not follow from Proposition 1 off the manifold: there are states with e e_dot > 0
  and V_dot > 0 for the paper's parameters, and for every mu > 0. The proof of Theorem 1 is incomplete.

Run ``python derivations/eq24_composite_lyapunov.py``.
"""

from __future__ import annotations

import math
import sys

import numpy as np
import sympy as sp
from _common import (
    HOLDS,
    LOOSE,
    PAPER_AIRSPEED,
    PAPER_GAINS,
    PAPER_PATHS,
    PAPER_WIND,
    WRONG,
    Finding,
    chi_t,
    e,
    eps,
    eta,
    is_zero,
    mu,
    run,
    v_g,
)

from acvf_design.codegen.load import load_program
from acvf_design.laws.base import sat
from acvf_design.laws.derive import derive
from acvf_design.sim.model import Model, ground_speed
from acvf_design.sim.simulate import simulate

chi_tilde = sp.Symbol("chi_tilde", real=True)
e_dot = sp.Symbol("e_dot", real=True)
d = sp.Symbol("d", nonnegative=True)


def composite_vdot() -> sp.Expr:
    """(23) with chi_tilde_dot = -eta sat(chi_tilde/eps), the closed loop under (19) (see eq19_sat_command.py)."""
    return e * e_dot + mu * chi_tilde * (-eta * sat(chi_tilde / eps))


def check_first_line() -> Finding:
    """V_dot = e e_dot - mu eta sat(chi_tilde/eps) chi_tilde, and the package's vdot is that expression."""
    assert sp.simplify(composite_vdot() - (e * e_dot - mu * eta * sat(chi_tilde / eps) * chi_tilde)) == 0
    rng = np.random.default_rng(24)
    for text in PAPER_PATHS:
        derivation = derive(text)
        analysis = load_program(derivation.analysis)
        n = 400
        xs, ys = rng.uniform(-150, 150, n), rng.uniform(-200, 200, n)
        chis, speeds = rng.uniform(-math.pi, math.pi, n), rng.uniform(5, 15, n)
        gains = {"k": 0.12, "eta": 1.4, "eps": 0.6, "alpha": 2.0, "mu": 0.3}
        out = analysis(xs, ys, chis, speeds, **gains)
        expected = out["e"] * out["e_dot"] - gains["mu"] * gains["eta"] * np.clip(out["chi_tilde"] / gains["eps"], -1, 1) * out["chi_tilde"]
        assert np.allclose(out["vdot"], expected, rtol=1e-9, atol=1e-9), text
    return Finding(HOLDS, "first line of (24): V_dot = e e_dot - mu eta sat(chi_tilde/eps) chi_tilde (and acvf_design's vdot equals it)")


def check_case_inside_layer() -> Finding:
    """|chi_tilde| < eps: sat = chi_tilde/eps, V_dot = e e_dot - (mu eta/eps) chi_tilde^2, as printed."""
    inside = composite_vdot().subs(sat(chi_tilde / eps), chi_tilde / eps)
    assert sp.simplify(inside - (e * e_dot - mu * eta / eps * chi_tilde**2)) == 0
    # and numerically through sat itself, strictly inside the layer
    for ratio in (-0.999, -0.5, 0.0, 0.25, 0.999):
        value = composite_vdot().subs({chi_tilde: ratio * eps}).subs({eps: 0.7, mu: 2.0, eta: 1.5, e: 3.0, e_dot: -1.0})
        want = 3.0 * -1.0 - 2.0 * 1.5 / 0.7 * (ratio * 0.7) ** 2
        assert math.isclose(float(value), want, rel_tol=1e-12, abs_tol=1e-12)
    return Finding(HOLDS, "case |chi_tilde| < eps of (24): e e_dot - (mu eta/eps) chi_tilde^2, as printed")


def check_case_outside_layer() -> Finding:
    """|chi_tilde| >= eps: sat = sign, so the term is -mu eta |chi_tilde|, not the printed -(mu eta/eps)|chi_tilde|."""
    true_values, printed_values = [], []
    for chi_tilde_value in (eps + d, -(eps + d)):
        vdot = sp.simplify(composite_vdot().subs(chi_tilde, chi_tilde_value))
        true = e * e_dot - mu * eta * sp.Abs(chi_tilde_value)
        printed = e * e_dot - mu * eta / eps * sp.Abs(chi_tilde_value)
        assert sp.simplify(vdot - true) == 0, vdot
        true_values.append(true)
        printed_values.append(printed)
        # The printed case differs by mu eta |chi_tilde| (1/eps - 1): zero only for eps = 1.
        gap = sp.factor(sp.simplify(printed - true))
        assert sp.simplify(gap - mu * eta * (eps + d) * (eps - 1) / eps) == 0, gap
        assert sp.solve(sp.Eq(gap, 0), eps) == [1]
    # The true V_dot is continuous across |chi_tilde| = eps; the printed one jumps from -mu eta eps to -mu eta.
    inside_at_edge = (e * e_dot - mu * eta / eps * chi_tilde**2).subs(chi_tilde, eps)
    assert sp.simplify(true_values[0].subs(d, 0) - inside_at_edge) == 0
    assert sp.simplify(printed_values[0].subs(d, 0) - inside_at_edge - mu * eta * (eps - 1)) == 0
    # The package, at eps = 0.5 and |chi_tilde| = 1: V_dot - e e_dot = -mu eta |chi_tilde| = -1, not -2.
    analysis = load_program(derive(PAPER_PATHS[0]).analysis, backend="math")
    guidance = load_program(derive(PAPER_PATHS[0]).program, backend="math")
    gains = {"k": 0.12, "eta": 1.0, "eps": 0.5, "alpha": 1.0}
    chi_d = guidance(0.0, -10.0, 0.0, 10.0, **gains)["chi_d"]
    out = analysis(0.0, -10.0, chi_d + 1.0, 10.0, **gains, mu=1.0)
    assert math.isclose(out["chi_tilde"], 1.0, rel_tol=1e-12)
    assert math.isclose(out["vdot"] - out["e"] * out["e_dot"], -1.0, rel_tol=1e-12)
    return Finding(
        WRONG,
        "case |chi_tilde| >= eps of (24) is printed e e_dot - (mu eta/eps)|chi_tilde|; it is e e_dot - mu eta |chi_tilde| "
        "(sat = sign there). They agree only for eps = 1 (the paper's value, so Table I is unaffected); the printed form "
        "would make V_dot jump at |chi_tilde| = eps, the true one is continuous",
    )


def _paper_state() -> dict[str, float]:
    """The analysis terms at (x, y, chi) = (0, -10, -90 deg) on the parabola, paper gains and wind, mu = 1."""
    model = Model.from_degrees(PAPER_AIRSPEED, *PAPER_WIND)
    chi_value = -math.pi / 2
    speed = float(ground_speed(chi_value, model.airspeed, *model.wind, xp=math))
    analysis = load_program(derive(PAPER_PATHS[0]).analysis, backend="math")
    out = dict(analysis(0.0, -10.0, chi_value, speed, **PAPER_GAINS, mu=1.0))
    out["v_g"] = speed
    return out


def check_theorem1_step() -> Finding:
    """Off the manifold, e e_dot can be positive and so can V_dot, for the paper's parameters."""
    out = _paper_state()
    e_edot = out["e"] * out["e_dot"]
    assert out["e"] == 10.0 and e_edot > 0 and out["vdot"] > 0, out
    # Symbolically: at chi = chi_t - pi/2, e_dot = v_g/cos chi_t > 0 whatever e is.
    assert is_zero(v_g * sp.sin(chi_t - (chi_t - sp.pi / 2)) / sp.cos(chi_t) - v_g / sp.cos(chi_t))
    return Finding(
        WRONG,
        f"the proof's 'from Proposition 1, e e_dot < 0 for all e != 0' needs chi = chi_d; at (x, y, chi) = (0, -10 m, -90 deg) "
        f"on y = 0.008x^2 with the paper's k, eta, eps, wind and mu = 1: e = 10 m, chi_tilde = {out['chi_tilde']:.3f} rad, "
        f"v_g = {out['v_g']:.3f} m/s, e e_dot = {e_edot:.2f} > 0 and V_dot = {out['vdot']:.2f} > 0",
    )


def check_no_mu_repairs_it() -> Finding:
    """For every mu > 0 there are states with V_dot > 0: e (v_a - v_w) - mu eta pi > 0 once e is large enough."""
    model = Model.from_degrees(PAPER_AIRSPEED, *PAPER_WIND)
    wx, wy = model.wind
    courses = np.linspace(-math.pi, math.pi, 7201)
    v_min = float(ground_speed(courses, model.airspeed, wx, wy).min())
    assert v_min >= model.airspeed - model.wind_speed - 1e-9
    # V_dot >= e v_g/cos(chi_t) - mu eta |chi_tilde| >= e (v_a - v_w) - mu eta pi at chi = chi_t - pi/2, e > 0.
    bound = e * (model.airspeed - model.wind_speed) - mu * eta * sp.pi
    threshold = sp.solve(sp.Eq(bound, 0), e)[0]
    worst = []
    for text in PAPER_PATHS:
        derivation = derive(text)
        analysis, guidance = load_program(derivation.analysis, backend="math"), load_program(derivation.program, backend="math")
        for mu_value in (0.01, 0.1, 1.0, 10.0, 100.0):
            e_value = 1.01 * float(threshold.subs({mu: mu_value, eta: PAPER_GAINS["eta"]})) + 0.1
            for x_value in (-80.0, 0.0, 55.0):
                f_x = guidance(x_value, 0.0, 0.0, 1.0, **PAPER_GAINS)["e"]
                chi_t_value = guidance(x_value, 0.0, 0.0, 1.0, **PAPER_GAINS)["chi_t"]
                chi_value = chi_t_value - math.pi / 2
                speed = float(ground_speed(chi_value, model.airspeed, wx, wy, xp=math))
                out = analysis(x_value, f_x - e_value, chi_value, speed, **PAPER_GAINS, mu=mu_value)
                assert out["e_dot"] > 0 and out["vdot"] > 0, (text, mu_value, x_value, out)
                worst.append(out["vdot"])
    return Finding(
        WRONG,
        f"no mu rescues (24): for every mu, at chi = chi_t - pi/2 and e > mu eta pi/(v_a - v_w) = {float(threshold.subs({mu: 1, eta: 1})):.3f} mu m "
        f"V_dot > 0 (checked for mu = 0.01 ... 100 on the three paper paths, min V_dot {min(worst):.3g}); V is not a Lyapunov "
        "function of the closed loop, so Theorem 1 is not proven by (24)",
    )


def check_closed_loop_still_converges() -> Finding:
    """From that state V rises at first, but the closed loop converges: the conclusion may hold, the proof does not."""
    model = Model.from_degrees(PAPER_AIRSPEED, *PAPER_WIND)
    result = simulate(PAPER_PATHS[0], "proposed", (0.0, -10.0, -math.pi / 2), model, dict(PAPER_GAINS), duration=20.0)
    lyapunov = 0.5 * result.history["e"] ** 2 + 0.5 * result.history["chi_tilde"] ** 2
    peak = int(np.argmax(result.history["e"]))
    assert lyapunov[100] > lyapunov[0] and result.history["e"][peak] > 10.0
    assert result.metrics.settled and abs(result.metrics.final_error_m) < 1e-3
    return Finding(
        LOOSE,
        f"simulated from that state (RK4, 1 ms): V grows from {lyapunov[0]:.1f} to {lyapunov.max():.1f}, e peaks at "
        f"{result.history['e'][peak]:.2f} m at t = {result.history['t'][peak]:.2f} s, and the run still settles "
        f"(|e| <= 0.2 m after {result.metrics.settling_time_s:.2f} s). Since chi_tilde_dot = -eta sat(chi_tilde/eps) does not "
        "depend on e, a cascade argument (chi_tilde -> 0 on its own, then Proposition 1 with a vanishing perturbation) "
        "is the natural repair; it is not made here",
    )


CHECKS = (
    check_first_line,
    check_case_inside_layer,
    check_case_outside_layer,
    check_theorem1_step,
    check_no_mu_repairs_it,
    check_closed_loop_still_converges,
)


def main() -> int:
    """Print the findings on eqs. (21)-(24) and Theorem 1; non-zero if any check fails."""
    return run("Eqs. (21)-(24), Theorem 1: composite Lyapunov function", CHECKS)


if __name__ == "__main__":
    sys.exit(main())
