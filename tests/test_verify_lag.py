"""``verify`` with a roll lag: which claims still hold when the bank is a state, and the counterexamples where not.

The counterexamples are checked independently: χ̃ and V = e²/2 + μχ̃²/2 are typed here from the paper's
closed forms (eqs. (4), (6), (7)) and differentiated by central differences along the lagged vector
field, ẋ = v_g cos χ, ẏ = v_g sin χ, χ̇ = (g/v_g) tan φ cos(χ − ψ).
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from cli_checks import one_line_error, run_cli

from acvf_design.analysis.boxes import Box
from acvf_design.analysis.verify import VerifyOptions, verify
from acvf_design.analysis.verify.claims import LAG_FAILS, LAG_HOLDS, LAG_NOT_SHOWN
from acvf_design.sim.model import GRAVITY, Model, crab_cosine, ground_speed

PATH = "10*sin(0.05*x)"
LAGGED = Model.from_degrees(10.0, 5.0, 30.0, roll_tau=0.5)
K, ETA, EPS, MU = 0.12, 1.0, 1.0, 1.0
QUICK = {"samples": 512, "refine": False, "certify": False, "run_duration": 0}


@pytest.fixture(scope="module")
def lagged():
    options = VerifyOptions(**QUICK, montecarlo_cases=4, montecarlo_duration=3.0, montecarlo_dt=0.01)
    return verify(PATH, model=LAGGED, options=options)


def chi_tilde(x, y, chi):
    """χ̃ = wrap(χ − χ_d) with the paper's arccosine field (eq. (7)) on y = 10 sin(0.05 x)."""
    e = 10 * math.sin(0.05 * x) - y
    chi_t = math.atan(0.5 * math.cos(0.05 * x))
    if e <= 0:
        chi_d = chi_t - math.pi / 2 + math.acos(1 - math.exp(K * e))
    else:
        chi_d = chi_t + math.pi / 2 - math.acos(1 - math.exp(-K * e))
    return math.atan2(math.sin(chi - chi_d), math.cos(chi - chi_d)), e


def along_the_lagged_field(point, h=1e-6):
    """(dχ̃/dt, dV/dt) at the point (the bank held) by central differences."""
    x, y, chi, phi = point["x"], point["y"], point["chi"], point["phi"]
    wx, wy = LAGGED.wind

    def moved(s):
        v_g = ground_speed(chi, LAGGED.airspeed, wx, wy)
        chi_dot = GRAVITY / v_g * math.tan(phi) * crab_cosine(chi, LAGGED.airspeed, wx, wy)
        ct, e = chi_tilde(x + s * v_g * math.cos(chi), y + s * v_g * math.sin(chi), chi + s * chi_dot)
        return ct, e * e / 2 + MU * ct * ct / 2

    (c1, v1), (c0, v0) = moved(h), moved(-h)
    return (c1 - c0) / (2 * h), (v1 - v0) / (2 * h)


def test_each_claim_is_read_for_the_lagged_model(lagged):
    lag = lagged.lag
    assert lag.verdicts == {"manifold": LAG_HOLDS, "reaching": LAG_FAILS, "composite": LAG_FAILS, "cascade": LAG_NOT_SHOWN,
                            "convergence": LAG_FAILS}  # fmt: skip
    assert "tau = 0" in lag.kinematic_results and "eq. (3)" in lag.premise
    # the tau = 0 proofs still stand, and are said to be about tau = 0
    assert lagged.manifold.status == "certified" and lagged.cascade.status == "certified"
    assert "the tau = 0 symbolic proof" in lag.manifold.how
    assert "reaching identity, fails" in lag.cascade.how
    assert lag.sampling["dimensions"] == ["x", "e", "chi", "phi"] and lag.sampling["phi_deg"] == pytest.approx([-60.0, 60.0])


def test_the_reaching_counterexample_is_one_along_the_lagged_field(lagged):
    ce = lagged.lag.reaching.counterexample
    rate, _ = along_the_lagged_field(ce)
    assert rate == pytest.approx(ce["chi_tilde_dot"], abs=1e-5)
    wanted = -ETA * float(np.clip(ce["chi_tilde"] / EPS, -1, 1))  # (18) under sat
    assert ce["chi_tilde_dot_commanded"] == pytest.approx(wanted, abs=1e-9)
    assert abs(rate - wanted) > 1e-3


def test_the_composite_counterexample_has_a_growing_v_along_the_lagged_field(lagged):
    claim = lagged.lag.composite
    assert 0 < claim.violations <= claim.samples == 512
    ce = claim.counterexample
    _, vdot = along_the_lagged_field(ce)
    assert vdot == pytest.approx(ce["vdot"], rel=1e-5) and vdot > 0


def test_the_lagged_runs_that_do_not_settle_name_a_start(lagged):
    claim = lagged.lag.convergence
    assert claim.samples == 4 and claim.violations >= 1
    ce = claim.counterexample
    assert ce["finite"] and abs(ce["final_error_m"]) > 0.2 and -60.0 <= ce["phi_deg"] <= 60.0


def test_the_lagged_loop_settles_near_a_line():
    """A straight path, starts near it: every lagged run settles, so the convergence claim holds (in the samples)."""
    model = Model.from_degrees(10.0, 5.0, 30.0, bank_limit_deg=20.0, roll_tau=0.5)
    options = VerifyOptions(**QUICK, montecarlo_cases=4, montecarlo_duration=20.0, montecarlo_dt=0.01)
    r = verify("0.1*x", model=model, box=Box((-10.0, 10.0), (-2.0, 2.0), (-0.5, 0.5)), options=options)
    assert r.lag.convergence.verdict == LAG_HOLDS and r.lag.convergence.violations == 0
    assert "4 of 4 runs settle" in r.lag.convergence.how
    assert r.lag.sampling["phi_deg"] == pytest.approx([-20.0, 20.0])  # the bank limit bounds the sampled bank


def test_the_json_has_a_lag_section_only_with_a_lag(lagged):
    d = lagged.to_dict()
    json.dumps(d, allow_nan=False)
    assert d["lag"]["reaching"]["verdict"] == LAG_FAILS and d["problem"]["roll_tau_s"] == 0.5
    assert "With the roll lag (tau = 0.5 s)" in d["verdict"] and "lagged runs settle: fails" in lagged.summary()
    plain = verify(PATH, options=VerifyOptions(**QUICK)).to_dict()
    assert "lag" not in plain and "roll_tau_s" not in plain["problem"] and "roll lag" not in plain["verdict"]
    assert set(plain["statuses"]) == set(d["statuses"])


def test_on_a_curve_the_lag_section_says_what_was_not_sampled():
    r = verify("implicit: x**2 + y**2 - 2500", model=LAGGED, options=VerifyOptions(samples=256))
    assert r.lag.chart == "curve" and r.lag.verdicts["manifold"] == LAG_HOLDS
    assert {r.lag.verdicts[name] for name in ("reaching", "composite", "cascade", "convergence")} == {LAG_NOT_SHOWN}
    assert r.to_dict()["lag"]["composite"]["verdict"] == LAG_NOT_SHOWN


def test_cli_verify_roll_tau_lists_the_lagged_claims(capsys):
    rc, out, err = run_cli(capsys, "verify", "--roll-tau", "0.5", "--samples", "256", "--mc-cases", "2", "--mc-duration", "1",
                           "--mc-dt", "0.01", "--no-refine", "--no-certify", "--json")  # fmt: skip
    assert rc == 0, err
    payload = json.loads(out)
    assert payload["lag"]["manifold"]["verdict"] == LAG_HOLDS and payload["lag"]["cascade"]["verdict"] == LAG_NOT_SHOWN
    rc, out, err = run_cli(capsys, "verify", "--roll-tau", "0.5", "--samples", "256", "--mc-cases", "0", "--no-refine", "--no-certify")
    assert rc == 0, err
    assert "With the roll lag (tau = 0.5 s)" in out and "reaching condition (18): fails" in out
    assert "lagged runs settle: not shown: no runs flown" in out
    rc, _, err = run_cli(capsys, "verify", "--roll-tau", "0.5", "--a-max", "5", "--samples", "256")
    assert "roll lag or a_max, not both" in one_line_error(rc, err)
