"""What a verification found: one typed result per claim, the result of the whole run, its summary, verdict and figure.

- :class:`ManifoldClaim` — Proposition 1 (V̇₁ < 0 on the manifold χ = χ_d);
- :class:`ReachingClaim` — the reaching condition (18);
- :class:`CompositeClaim` — Theorem 1's composite V̇, with its counterexample, the region estimate
  (:class:`~acvf_design.analysis.verify.region.RegionEstimate`), the bound for every μ
  (:class:`~acvf_design.analysis.verify.counterexample.AnyMuBound`) and the run from the counterexample
  (:class:`~acvf_design.analysis.verify.counterexample.CounterexampleRun`);
- :class:`CascadeClaim` — the convergence argument (explicit paths, :func:`~acvf_design.analysis.verify.cascade.cascade_section`);
- :class:`NormalisedErrorClaim` and :class:`GuardRegions` — on curves, the normalised e²/2 shown beside V₁ = φ²/2
  and the named regions the checks exclude;
- :class:`LagSection` — with a roll lag (``Model.lagged``), which claims hold for the lagged model (one
  :class:`LagClaim` each: holds, not shown, or fails with a counterexample); the claims above are then the
  τ = 0 model's;
- :class:`VerificationResult` — all of them, with the problem, the sampling, the Monte Carlo runs
  (:class:`~acvf_design.analysis.montecarlo.MonteCarloResult`) and the verdict.

Each has ``to_dict()``: the JSON section of ``acvf verify --json`` and of the report's ``results.json``. A
field marked for one chart (explicit path or curve) is left out of the other's JSON, so each chart keeps the
keys it has always had.
"""

from __future__ import annotations

import math
import platform
from dataclasses import dataclass, field, fields
from importlib import metadata
from typing import TYPE_CHECKING, Any

import numpy as np

from acvf_design.fileio import jsonable
from acvf_design.version import __version__

if TYPE_CHECKING:
    from acvf_design.analysis.boxes import Box, CurveBox
    from acvf_design.analysis.montecarlo import MonteCarloResult
    from acvf_design.analysis.verify.counterexample import AnyMuBound, CounterexampleRun
    from acvf_design.analysis.verify.region import RegionEstimate
    from acvf_design.analysis.verify.symbolic import ManifoldCertificate

#: The chart of an explicit path y = f(x), sampled over (x, e, chi).
EXPLICIT = "explicit"
#: The chart of an implicit or parametric curve, sampled over (x, y) and (x, y, chi).
CURVE = "curve"


def _only(chart: str, default: Any = None) -> Any:
    """A field that is part of the JSON of one chart only (:data:`EXPLICIT` or :data:`CURVE`)."""
    return field(default=default, metadata={"chart": chart})


def _when(status: str, default: Any = None) -> Any:
    """A field that is part of the JSON only when the claim is ``certified`` (``status`` "certified") or not ("other")."""
    return field(default=default, metadata={"when": status})


def _optional(default: Any = None) -> Any:
    """A field that is left out of the JSON when it is None."""
    return field(default=default, metadata={"optional": True})


def versions() -> dict[str, str]:
    """Versions of the toolkit and of the libraries a verification result depends on (its provenance)."""
    out = {"acvf_design": __version__, "python": platform.python_version()}
    for name in ("numpy", "scipy", "sympy", "casadi", "mpmath", "python-flint"):
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = "not installed"
    return out


class Section:
    """A JSON section of a result: its fields in order, those of the other chart (``chart``) and empty optional ones left out."""

    chart: str

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form (no NaN: missing values are None)."""
        out: dict[str, Any] = {}
        certified = getattr(self, "status", None) == "certified"
        for f in fields(self):  # type: ignore[arg-type]
            if f.name == "chart":
                continue
            chart, status = f.metadata.get("chart"), f.metadata.get("when")
            if chart is not None and chart != self.chart:
                continue
            if status is not None and (status == "certified") != certified:
                continue
            value = getattr(self, f.name)
            if value is None and f.metadata.get("optional"):
                continue
            out[f.name] = value.to_dict() if hasattr(value, "to_dict") else value
        return jsonable(out)


@dataclass(kw_only=True)
class Problem(Section):
    """What was verified: path, law, gains (with μ), airspeed (m/s), wind (m/s, deg toward) and the box.

    Attributes
    ----------
    path
        The path's text, as parsed.
    path_description
        The path in words (:meth:`~acvf_design.paths.PathSpec.describe`).
    kind, direction
        Curves: ``"implicit"`` or ``"parametric"``, and the direction of travel (±1).
    law
        The law's name.
    params
        The resolved law parameters, with ``mu``.
    airspeed
        v_a (m/s).
    wind_speed, wind_direction_deg
        v_w (m/s) and the direction it blows toward (deg).
    a_max, bank_limit_deg, course_rate
        Explicit paths: the model's turn limits (m/s², deg; None when unlimited) and how the course rate is flown.
    roll_tau_s, roll_rate_limit_deg_s, roll_delay_s
        With a roll lag: its time constant (s), rate limit (deg/s) and delay (s); left out of the JSON without one.
    box
        The sampled :class:`~acvf_design.analysis.boxes.Box` or :class:`~acvf_design.analysis.boxes.CurveBox`.
    chart
        :data:`EXPLICIT` or :data:`CURVE`: which chart's fields the JSON keeps.

    Examples
    --------
    >>> from acvf_design.analysis.boxes import Box
    >>> from acvf_design.analysis.verify import Problem
    >>> problem = Problem(path="10*sin(0.05*x)", path_description="y = 10 sin(0.05 x)", law="proposed",
    ...                   params={"k": 0.12, "mu": 1.0}, airspeed=10.0, wind_speed=5.0, wind_direction_deg=30.0, box=Box())
    >>> d = problem.to_dict()
    >>> "kind" in d, d["a_max"], d["box"]["e"]  # no curve fields on an explicit path
    (False, None, [-40.0, 40.0])
    """

    path: str
    path_description: str
    kind: str | None = _only(CURVE)
    direction: int | None = _only(CURVE)
    law: str
    params: dict[str, float]
    airspeed: float
    wind_speed: float
    wind_direction_deg: float
    a_max: float | None = _only(EXPLICIT)
    bank_limit_deg: float | None = _only(EXPLICIT)
    course_rate: str | None = _only(EXPLICIT)
    roll_tau_s: float | None = _optional()
    roll_rate_limit_deg_s: float | None = _optional()
    roll_delay_s: float | None = _optional()
    box: Box | CurveBox
    chart: str = EXPLICIT


@dataclass(kw_only=True)
class Sampling(Section):
    """The sampling design: Sobol (scrambled, seeded) or grid, the samples, the chunk size, how samples are placed.

    Attributes
    ----------
    design
        ``"sobol"`` or ``"grid"``.
    scrambled
        Whether the Sobol points are scrambled.
    seed
        Seed of the scrambling.
    samples
        Samples evaluated (a grid's cube; per check on curves).
    chunk
        Samples evaluated at once.
    dimensions
        The sampled coordinates (on curves: per check, ``manifold`` and ``composite``).
    placement
        How a sample becomes a state (y = f(x) − e, the course, the ground speed).
    note
        A caveat about the design (left out of the JSON when None).
    per_axis
        Grid design: points per axis (left out of the JSON when None).
    chart
        :data:`EXPLICIT` or :data:`CURVE`.

    Examples
    --------
    >>> from acvf_design.analysis.verify import Sampling
    >>> sampling = Sampling(design="sobol", scrambled=True, seed=0, samples=1024, chunk=1024,
    ...                     dimensions=["x", "e", "chi"], placement="y = f(x) - e")
    >>> sorted(sampling.to_dict())  # note and per_axis are None: left out
    ['chunk', 'design', 'dimensions', 'placement', 'samples', 'scrambled', 'seed']
    """

    design: str
    scrambled: bool
    seed: int
    samples: int
    chunk: int
    dimensions: list[str] | dict[str, list[str]]
    placement: str
    note: str | None = _optional()
    per_axis: int | None = _optional()
    chart: str = EXPLICIT


@dataclass(kw_only=True)
class ManifoldClaim(Section):
    """Proposition 1: V̇₁ < 0 on the manifold χ = χ_d (on curves V₁ is φ²/2 or e²/2, outside the guard regions).

    Attributes
    ----------
    status
        A :class:`~acvf_design.analysis.verify.violations.Status` value; ``proof`` (explicit paths) names
        how it was established — ``symbolic``, ``interval`` or ``sampled`` — and ``scope`` what it covers.
    max_vdot
        Largest sampled V̇₁ on the manifold.
    argmax
        Where it is (x, y, e and χ_d).
    symbolic_proof, certificate
        Explicit paths: the symbolic sign proof (JSON-ready record) and the interval certificate on
        ``|e| >= e_min`` (None when not attempted).
    violation_region
        Curves: the violations' count, x and y ranges and worst value.
    claim
        The claim, in words.
    lyapunov_function, rate
        Curves: V₁ (``phi^2/2`` or ``e^2/2``) and its rate on the manifold, in words.
    proof, scope
        How the status was established and what it covers.
    samples, samples_checked, samples_on_curve
        Samples taken; on curves those outside the guard regions and those on the curve (V̇₁ = 0 there).
    violations
        Samples with V̇₁ above its limit.
    max_vdot_abs_e_ge_e_min, e_min
        Explicit paths: the largest sampled V̇₁ where ``|e| >= e_min``, and ``e_min`` (m).
    ground_speed
        How v_g is taken along χ_d.
    projection_check_max_abs_w_star_minus_true
        Parametric curves: the largest gap between the program's closest parameter and the true one
        (left out of the JSON when None).
    chart
        :data:`EXPLICIT` or :data:`CURVE`.

    Examples
    --------
    >>> from acvf_design.analysis.verify import ManifoldClaim
    >>> claim = ManifoldClaim(claim="V1dot < 0 on chi = chi_d", status="no_violation_sampled", scope="the sampled box",
    ...                       samples=256, violations=0, max_vdot=-0.5, argmax=None, chart="curve")
    >>> d = claim.to_dict()
    >>> d["samples"], "e_min" in d, "samples_checked" in d  # a curve's fields only
    (256, False, True)
    """

    claim: str
    lyapunov_function: str | None = _only(CURVE)
    rate: str | None = _only(CURVE)
    status: str
    proof: str | None = _only(EXPLICIT)
    scope: str
    symbolic_proof: dict[str, Any] | None = _only(EXPLICIT)
    samples: int
    samples_checked: int | None = _only(CURVE)
    samples_on_curve: int | None = _only(CURVE)
    violations: int
    violation_region: dict[str, Any] | None = _only(CURVE)
    max_vdot: float | None
    max_vdot_abs_e_ge_e_min: float | None = _only(EXPLICIT)
    e_min: float | None = _only(EXPLICIT)
    argmax: dict[str, float] | None
    certificate: ManifoldCertificate | None = _only(EXPLICIT)
    ground_speed: str = "v_g along chi_d from the wind triangle"
    projection_check_max_abs_w_star_minus_true: float | None = field(default=None, metadata={"chart": CURVE, "optional": True})
    chart: str = EXPLICIT


@dataclass(kw_only=True)
class NormalisedErrorClaim(Section):
    """On an implicit curve, e²/2 with the normalised e = s φ/|∇φ| on the manifold: shown beside V₁ = φ²/2, not claimed.

    Attributes
    ----------
    claim
        What is shown, in words.
    lyapunov_function
        ``"e^2/2 (normalised e)"``.
    status
        ``counterexample`` or ``no_violation_sampled``.
    violations
        Samples where e²/2 grows on the manifold beyond rounding.
    violation_region
        The violations' count, x and y ranges and worst value.
    max_vdot
        The largest sampled rate of e²/2, or None.
    chart
        :data:`CURVE`.

    Examples
    --------
    >>> from acvf_design.analysis.verify import NormalisedErrorClaim
    >>> claim = NormalisedErrorClaim(claim="e^2/2 decreases", lyapunov_function="e^2/2 (normalised e)",
    ...                              status="counterexample", violations=3, violation_region=None, max_vdot=0.2)
    >>> claim.to_dict()["violations"], claim.chart
    (3, 'curve')
    """

    claim: str
    lyapunov_function: str
    status: str
    violations: int
    violation_region: dict[str, Any] | None
    max_vdot: float | None
    chart: str = CURVE


@dataclass(kw_only=True)
class CompositeClaim(Section):
    """Theorem 1's proof step: V̇ < 0 for the composite V = V₁ + μχ̃²/2 over the whole box.

    Attributes
    ----------
    status
        ``counterexample`` or ``no_violation_sampled`` (the top-level status of the result).
    max_vdot, argmax
        Largest V̇ found (refined with IPOPT on explicit paths) and where.
    counterexample
        The violation at the largest V̇ (its V̇ split as e ė + μV̇₂ and enclosed in interval arithmetic
        on explicit paths), or None.
    region
        Explicit paths: the region estimate (no sublevel set is certified).
    any_mu
        Explicit paths: the bound that makes V a Lyapunov function for no μ.
    run_from_counterexample
        Explicit paths: the closed loop flown from the counterexample, or None.
    claim
        The claim, in words.
    proof, scope
        Explicit paths: how the status was established; what the samples cover.
    samples, samples_checked
        Samples taken; on curves those outside the guard regions.
    violations, violation_fraction
        Samples with V̇ above its limit, and (explicit paths) their fraction.
    max_vdot_sampled
        Explicit paths: the largest V̇ among the samples, before refinement.
    worst_samples, refinements
        Explicit paths: the worst samples, largest V̇ first, and one record per IPOPT start.
    local_mu_threshold, local_analysis
        Explicit paths: μ above which V̇'s quadratic part at the origin is negative definite (sat law), and
        the linearisation's record (:func:`~acvf_design.analysis.verify.cascade.local_mu_threshold`).
    tolerance
        Explicit paths: what counts as a violation, in words.
    chart
        :data:`EXPLICIT` or :data:`CURVE`.

    Examples
    --------
    >>> from acvf_design.analysis.verify import CompositeClaim
    >>> claim = CompositeClaim(claim="Vdot < 0", status="counterexample", scope="the sampled box", samples=1024,
    ...                        violations=12, max_vdot=3.5, argmax=None, counterexample={"x": 1.0, "vdot": 3.5})
    >>> d = claim.to_dict()
    >>> d["status"], d["counterexample"]["vdot"], d["region"], "samples_checked" in d
    ('counterexample', 3.5, None, False)
    """

    claim: str
    status: str
    proof: str | None = _only(EXPLICIT)
    scope: str
    samples: int
    samples_checked: int | None = _only(CURVE)
    violations: int
    violation_fraction: float | None = _only(EXPLICIT)
    max_vdot: float | None
    max_vdot_sampled: float | None = _only(EXPLICIT)
    argmax: dict[str, Any] | None
    counterexample: dict[str, Any] | None
    worst_samples: list[dict[str, float]] | None = _only(EXPLICIT)
    refinements: list[dict[str, Any]] | None = _only(EXPLICIT)
    region: RegionEstimate | None = _only(EXPLICIT)
    local_mu_threshold: float | None = _only(EXPLICIT)
    local_analysis: dict[str, Any] | None = _only(EXPLICIT)
    tolerance: str | None = _only(EXPLICIT)
    any_mu: AnyMuBound | None = _only(EXPLICIT)
    run_from_counterexample: CounterexampleRun | None = _only(EXPLICIT)
    chart: str = EXPLICIT


@dataclass(kw_only=True)
class ReachingClaim(Section):
    """The reaching condition (18) as the law realises it: dχ̃/dt = −η·switch(χ̃/ε).

    Attributes
    ----------
    status
        ``certified`` where the identity is proven along the closed-loop vector field (explicit paths),
        else sampled.
    max_abs_residual_sampled
        Largest sampled ``|dχ̃/dt + η switch(χ̃/ε)|`` (rad/s).
    field_proof
        Explicit paths: the symbolic proof record.
    literal_18_violations
        Explicit paths: samples where the literal (18), V̇₂ <= −η|χ̃|, fails.
    claim
        The claim, in words.
    proof, scope
        Explicit paths: how the status was established and what it covers.
    symbolic_identity
        Explicit paths: the identity is proven along the vector field (``field_proof`` certified).
    program_identity
        Explicit paths: the generated program's dχ̃/dt reduces to −η·switch(χ̃/ε)
        (:func:`~acvf_design.analysis.verify.symbolic.reaching_identity`).
    samples, samples_checked
        Samples taken (explicit paths); on curves those outside the guard regions.
    max_abs_vdot2_residual_sampled
        Explicit paths: the largest sampled ``|V̇₂ + η χ̃ switch(χ̃/ε)|`` (rad²/s).
    literal_18_holds_in_samples
        Explicit paths: no sample fails the literal (18).
    max_vdot2_plus_eta_abs_chi_tilde_outside_layer
        Explicit paths: the largest ``V̇₂ + η|χ̃|`` where ``|χ̃| >= ε``, or None.
    note
        Explicit paths: how (18) reads under the law's switching.
    chart
        :data:`EXPLICIT` or :data:`CURVE`.

    Examples
    --------
    >>> from acvf_design.analysis.verify import ReachingClaim
    >>> claim = ReachingClaim(claim="d chi~/dt = -eta sat(chi~/eps)", status="no_violation_sampled",
    ...                       samples_checked=512, max_abs_residual_sampled=0.0, chart="curve")
    >>> claim.to_dict()
    {'claim': 'd chi~/dt = -eta sat(chi~/eps)', 'status': 'no_violation_sampled', 'samples_checked': 512, 'max_abs_residual_sampled': 0.0}
    """

    claim: str
    status: str
    proof: str | None = _only(EXPLICIT)
    scope: str | None = _only(EXPLICIT)
    field_proof: dict[str, Any] | None = _only(EXPLICIT)
    symbolic_identity: bool | None = _only(EXPLICIT)
    program_identity: bool | None = _only(EXPLICIT)
    samples: int | None = _only(EXPLICIT)
    samples_checked: int | None = _only(CURVE)
    max_abs_residual_sampled: float
    max_abs_vdot2_residual_sampled: float | None = _only(EXPLICIT)
    literal_18_violations: int | None = _only(EXPLICIT)
    literal_18_holds_in_samples: bool | None = _only(EXPLICIT)
    max_vdot2_plus_eta_abs_chi_tilde_outside_layer: float | None = _only(EXPLICIT)
    note: str | None = _only(EXPLICIT)
    chart: str = EXPLICIT


@dataclass(kw_only=True)
class CascadeClaim(Section):
    """The cascade argument on an explicit path: every start converges; its constants are rigorous upper bounds.

    Attributes
    ----------
    status
        ``certified``, or ``not_attempted`` with the ``reason`` (the proofs it needs that did not hold).
    time_to_boundary_layer_s
        T₁: χ̃ is in the boundary layer |χ̃| <= ε (at 0 under the sign law) from then on.
    decay_rate_in_layer_per_s
        η/ε, the exponential rate of χ̃ inside the layer (None under the sign law).
    iss_constant_per_rad
        c of the ISS gain: e² decreases whenever |e| > −ln(1 − c|χ̃|)/k.
    chi_tilde_iss_threshold_rad, time_to_iss_region_s
        1/c (rounded down) and T₂, from when |χ̃| < 1/c.
    grad_norm_bound, e_rate_bound_m_per_s, e_bound_until_iss_region_m
        G >= |∇φ| on the box's x range, the bound G (v_a + v_w) on |ė| and on |e| before T₂ (None without G).
    claim, method
        What the argument proves and how, in words.
    reason
        ``not_attempted``: the proofs it needs that did not hold (in the JSON only then).
    scope
        ``certified``: the starts it covers. This and the constants are in the JSON only when certified.
    course_lipschitz_m_per_s
        L >= sup |d/dχ (v_g sin(χ_t − χ))| (m/s).
    iss_gain
        The ISS gain, in words.
    max_grad_norm_sampled
        The largest |∇φ| sampled along the path.
    chart
        :data:`EXPLICIT`.

    Examples
    --------
    >>> from acvf_design.analysis.verify import CascadeClaim
    >>> CascadeClaim(status="not_attempted", reason="the reaching identity (not proven)").to_dict()["reason"]
    'the reaching identity (not proven)'
    >>> sorted(CascadeClaim(status="certified", time_to_boundary_layer_s=2.14).to_dict())[:4]
    ['chi_tilde_iss_threshold_rad', 'claim', 'course_lipschitz_m_per_s', 'decay_rate_in_layer_per_s']
    """

    claim: str = "every start converges: chi~ -> 0 and e -> 0 (the cascade replaces Theorem 1's composite argument)"
    method: str = (
        "symbolic identities (Proposition 1's factorisation, the reaching identity) + closed-form bounds evaluated in arb, rounded up"
    )
    status: str
    reason: str | None = _when("other")
    scope: str | None = _when("certified")
    time_to_boundary_layer_s: float | None = _when("certified")
    decay_rate_in_layer_per_s: float | None = _when("certified")
    course_lipschitz_m_per_s: float | None = _when("certified")
    iss_constant_per_rad: float | None = _when("certified")
    iss_gain: str | None = _when("certified")
    chi_tilde_iss_threshold_rad: float | None = _when("certified")
    time_to_iss_region_s: float | None = _when("certified")
    grad_norm_bound: float | None = _when("certified")
    e_rate_bound_m_per_s: float | None = _when("certified")
    e_bound_until_iss_region_m: float | None = _when("certified")
    max_grad_norm_sampled: float | None = _when("certified")
    chart: str = EXPLICIT


@dataclass(kw_only=True)
class GuardRegions(Section):
    """The named regions a curve's checks exclude (never silently), with the samples each excluded.

    Attributes
    ----------
    regions
        One record per region: its ``name`` (and where it is), ``manifold_samples`` and ``composite_samples``
        (the samples of each check it excluded).
    excluded_fraction_manifold, excluded_fraction_composite
        The fraction of each check's samples excluded.
    chart
        :data:`CURVE`.

    Examples
    --------
    >>> from acvf_design.analysis.verify import GuardRegions
    >>> guards = GuardRegions(regions=[{"name": "gradient floor", "manifold_samples": 3, "composite_samples": 5}],
    ...                       excluded_fraction_manifold=3 / 256, excluded_fraction_composite=5 / 256)
    >>> guards.to_dict()["regions"][0]["name"], guards.chart
    ('gradient floor', 'curve')
    """

    regions: list[dict[str, Any]]
    excluded_fraction_manifold: float
    excluded_fraction_composite: float
    chart: str = CURVE


#: A claim holds for the lagged model (proven, or with ``how`` saying it was sampled or simulated).
LAG_HOLDS = "holds"
#: Not shown for the lagged model: its proof needs a premise the lag breaks, and nothing replaced it.
LAG_NOT_SHOWN = "not_shown"
#: Fails for the lagged model: a counterexample is given.
LAG_FAILS = "fails"
#: The verdicts a :class:`LagClaim` takes.
LAG_VERDICTS = (LAG_HOLDS, LAG_NOT_SHOWN, LAG_FAILS)
#: What the τ = 0 analysis takes for granted and a roll lag breaks (the cascade's premise among it).
LAG_PREMISE = (
    "the tau = 0 analysis takes the course to follow the commanded course through eq. (3), chi_dot = alpha (chi_c - chi), "
    "so that chi~ obeys the reaching identity; with the lag the course rate is the bank's, (g / v_g) tan(phi) cos(chi - psi), "
    "and the bank lags the command"
)


@dataclass(kw_only=True)
class LagClaim(Section):
    """One claim of the verification read for the roll-lagged model: holds, not shown, or fails (with a counterexample).

    Attributes
    ----------
    claim
        The claim, in words, as it reads for the lagged model.
    verdict
        :data:`LAG_HOLDS`, :data:`LAG_NOT_SHOWN` or :data:`LAG_FAILS`.
    how
        How that was established (the τ = 0 proof that carries over, sampling, simulation) or why not.
    samples, violations
        Samples (or runs) checked and how many violated the claim (left out of the JSON when None).
    counterexample
        The state, with φ, where the claim fails, and the values that show it (left out when None).

    Examples
    --------
    >>> from acvf_design.analysis.verify.claims import LagClaim
    >>> claim = LagClaim(claim="every start settles", verdict="fails", how="simulated", samples=8, violations=2,
    ...                  counterexample={"x": 1.0, "final_error_m": 0.7})
    >>> claim.to_dict()["verdict"], LagClaim(claim="c", verdict="holds", how="proof").to_dict()
    ('fails', {'claim': 'c', 'verdict': 'holds', 'how': 'proof'})
    """

    claim: str
    verdict: str
    how: str
    samples: int | None = _optional()
    violations: int | None = _optional()
    counterexample: dict[str, Any] | None = _optional()


@dataclass(kw_only=True)
class LagSection(Section):
    """Which claims hold with a roll lag: the bank φ is then a state and the course follows it, not eq. (3).

    The symbolic and interval proofs and the (x, e, χ) samples of the rest of the result are about the
    τ = 0 model (the same airspeed, wind and bank limit, the course rate realised at once); this section
    says, claim by claim, what carries over to the lagged model, from samples of (x, e, χ, φ) and runs of
    the lagged closed loop.

    Attributes
    ----------
    model
        The roll dynamics: ``time_constant_s``, ``rate_limit_deg_s``, ``delay_s`` and ``bank_limit_deg``.
    premise
        The premise of the τ = 0 analysis that the lag breaks, in words.
    kinematic_results
        What the other sections of the result are about, in words.
    manifold, reaching, composite, cascade, convergence
        One :class:`LagClaim` each (Proposition 1, the reaching condition (18), Theorem 1's composite V̇,
        the cascade argument, and the settling of runs of the lagged closed loop from sampled states).
    sampling
        The (x, e, χ, φ) samples and the runs: their count, seed, bank range and horizon.
    montecarlo
        What the result's Monte Carlo runs flew, in words (left out of the JSON when None).
    chart
        :data:`EXPLICIT` or :data:`CURVE`.

    Examples
    --------
    >>> from acvf_design.analysis.verify.claims import LagClaim, LagSection
    >>> held = LagClaim(claim="V1dot < 0 on chi = chi_d", verdict="holds", how="the tau = 0 proof")
    >>> section = LagSection(model={"time_constant_s": 0.5}, premise="p", kinematic_results="k", manifold=held,
    ...                      reaching=held, composite=held, cascade=held, convergence=held, sampling={})
    >>> section.verdicts["manifold"], sorted(section.to_dict())[:3]
    ('holds', ['cascade', 'composite', 'convergence'])
    """

    model: dict[str, Any]
    premise: str
    kinematic_results: str
    manifold: LagClaim
    reaching: LagClaim
    composite: LagClaim
    cascade: LagClaim
    convergence: LagClaim
    sampling: dict[str, Any]
    montecarlo: str | None = _optional()
    chart: str = EXPLICIT

    @property
    def claims(self) -> dict[str, LagClaim]:
        """The claims by name, in the order the summary lists them."""
        return {
            "manifold": self.manifold,
            "reaching": self.reaching,
            "composite": self.composite,
            "cascade": self.cascade,
            "convergence": self.convergence,
        }

    @property
    def verdicts(self) -> dict[str, str]:
        """Each claim's verdict for the lagged model (:data:`LAG_VERDICTS`)."""
        return {name: claim.verdict for name, claim in self.claims.items()}

    def lines(self) -> list[str]:
        """The section in a few lines: the end of the verdict (and so of the summary) with a roll lag."""
        tau = self.model["time_constant_s"]
        out = [f"With the roll lag (tau = {tau:g} s): {self.kinematic_results}"]
        names = {
            "manifold": "Proposition 1",
            "reaching": "reaching condition (18)",
            "composite": "Theorem 1's composite Vdot",
            "cascade": "cascade (convergence proof)",
            "convergence": "lagged runs settle",
        }
        for name, claim in self.claims.items():
            out.append(f"  {names[name]}: {claim.verdict.replace('_', ' ')}: {claim.how}")
        return out


@dataclass(kw_only=True)
class VerificationResult:
    """Everything a verification found, one typed result per claim; :meth:`to_dict` is its strict-JSON form.

    Attributes
    ----------
    problem
        Path, law, parameters (with μ), airspeed, wind and the box.
    sampling
        Design, seed, number of samples and chunk size.
    composite
        Theorem 1 (:class:`CompositeClaim`).
    manifold
        Proposition 1 (:class:`ManifoldClaim`).
    reaching
        Condition (18) (:class:`ReachingClaim`).
    cascade
        Explicit paths: what does hold when the composite claim fails (reaching time, decay rate, ISS gain); None on curves.
    montecarlo
        Explicit paths: the closed-loop runs from random starts (:class:`~acvf_design.analysis.montecarlo.MonteCarloResult`), or None.
    manifold_e2
        Implicit curves: the normalised e²/2 beside V₁ = φ²/2 (not claimed), else None.
    guards
        Curves: the excluded guard regions, else None.
    lag
        With a roll lag: which claims hold for the lagged model (:class:`LagSection`); the other sections are then
        the τ = 0 model's. None without one (and left out of the JSON).
    verdict
        What holds and what does not, in a few sentences.
    timing
        Wall-clock seconds of each stage.
    versions
        Versions of the toolkit and the libraries (provenance).
    points
        Curves: up to ``keep_points`` manifold sample points (n, 2) of each kind (``"v1_violations"``,
        ``"e2_violations"``, ``"excluded"``), for :meth:`plot`; not in :meth:`to_dict`.

    Examples
    --------
    >>> from acvf_design.analysis.verify import VerifyOptions, verify
    >>> r = verify("implicit: x**2 + y**2 - 2500", options=VerifyOptions(samples=256))
    >>> r.status, r.manifold.status, r.manifold.lyapunov_function, r.is_curve
    ('counterexample', 'no_violation_sampled', 'phi^2/2', True)
    >>> sorted(r.statuses)
    ['composite', 'manifold', 'manifold_e2', 'reaching']
    >>> r.to_dict()["manifold"]["samples_checked"] == r.manifold.samples_checked
    True
    """

    problem: Problem
    sampling: Sampling
    composite: CompositeClaim
    manifold: ManifoldClaim
    reaching: ReachingClaim
    cascade: CascadeClaim | None = None
    montecarlo: MonteCarloResult | None = None
    manifold_e2: NormalisedErrorClaim | None = None
    guards: GuardRegions | None = None
    lag: LagSection | None = None
    verdict: str
    timing: dict[str, float | None]
    versions: dict[str, str] = field(default_factory=versions)
    points: dict[str, np.ndarray] = field(default_factory=dict, repr=False)

    @property
    def is_curve(self) -> bool:
        """True for an implicit or parametric curve (sampled over (x, y)), False for an explicit path y = f(x)."""
        return self.problem.chart == CURVE

    @property
    def status(self) -> str:
        """The status of Theorem 1's composite claim (a :class:`~acvf_design.analysis.verify.violations.Status` value)."""
        return self.composite.status

    @property
    def statuses(self) -> dict[str, str]:
        """Every check's status by name (``composite``, ``manifold``, ``reaching`` and ``cascade`` or, on implicit curves, ``manifold_e2``)."""
        out = {"composite": self.composite.status, "manifold": self.manifold.status}
        if self.manifold_e2 is not None:
            out["manifold_e2"] = self.manifold_e2.status
        out["reaching"] = self.reaching.status
        if self.cascade is not None:
            out["cascade"] = self.cascade.status
        return out

    def __repr__(self) -> str:
        p = self.problem
        if self.is_curve:
            return (
                f"VerificationResult({p.law} on {p.path} ({p.kind}): {self.status!r}; "
                f"manifold {self.manifold.status!r}; reaching {self.reaching.status!r})"
            )
        return (
            f"VerificationResult({p.law} on y = {p.path}: {self.status!r}, max Vdot = {self.composite.max_vdot:.6g}; "
            f"manifold {self.manifold.status!r}; reaching {self.reaching.status!r})"
        )

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form (no NaN: missing values are None; :attr:`points` are not included)."""
        head = {
            "status": self.status,
            "statuses": self.statuses,
            "verdict": self.verdict,
            "problem": self.problem,
            "sampling": self.sampling,
        }
        if self.is_curve:
            body = {"manifold": self.manifold, "manifold_e2": self.manifold_e2, "composite": self.composite, "reaching": self.reaching}
            body["guards"] = self.guards
        else:
            body = {"composite": self.composite, "manifold": self.manifold, "reaching": self.reaching, "cascade": self.cascade}
            body["montecarlo"] = self.montecarlo
        if self.lag is not None:  # only with a roll lag: a run without one keeps its keys
            body["lag"] = self.lag
        out = {**head, **body, "timing_s": self.timing, "versions": self.versions}
        return jsonable({key: value.to_dict() if hasattr(value, "to_dict") else value for key, value in out.items()})

    def summary(self) -> str:
        """A few lines for people."""
        return _curve_summary(self) if self.is_curve else _path_summary(self)

    def plot(self, ax: Any = None) -> Any:
        """The samples that matter, drawn on ``ax`` (a new figure when None) without changing the matplotlib backend; returns the Axes.

        On an explicit path: the worst samples of V̇ in (x, e) coloured by V̇, the counterexample and the
        manifold's argmax. On a curve: the kept manifold samples in (x, y) (violations of V₁ and of the
        normalised e²/2, the excluded ones; ``keep_points`` > 0 for them to show) and the argmax.

        Parameters
        ----------
        ax
            Matplotlib Axes to draw on, or None for a new figure.

        Returns
        -------
        matplotlib.axes.Axes
            The Axes drawn on.
        """
        import matplotlib.pyplot as plt

        curve = self.is_curve
        if ax is None:
            _, ax = plt.subplots(figsize=(5.5, 4.5) if curve else (6.0, 4.0))
        box = self.problem.box
        argmax = self.manifold.argmax
        if curve:
            styles = {
                "excluded": ("0.7", "excluded (guard regions)"),
                "e2_violations": ("tab:orange", "e^2/2 grows"),
                "v1_violations": ("tab:red", "V1 grows"),
            }
            for key, (colour, label) in styles.items():
                pts = self.points.get(key)
                if pts is not None and len(pts):
                    ax.scatter(pts[:, 0], pts[:, 1], s=4, color=colour, label=f"{label} ({len(pts)})")
            if argmax:
                ax.plot(argmax["x"], argmax["y"], "k^", label="max V1dot on the manifold")
            ax.set_xlim(*box.x)
            ax.set_ylim(*box.y)  # type: ignore[union-attr]
            ax.set_aspect("equal", adjustable="box")
            ax.set_xlabel("x (m)")
            ax.set_ylabel("y (m)")
            ax.set_title(f"{self.problem.law} on {self.problem.path}: {self.status}", fontsize="small")
        else:
            worst = self.composite.worst_samples or []
            if worst:
                points = ax.scatter([w["x"] for w in worst], [w["e"] for w in worst], c=[w["vdot"] for w in worst], cmap="viridis", s=18)
                ax.figure.colorbar(points, ax=ax, label="sampled V̇ (m²/s)")
            ce = self.composite.counterexample
            if ce:
                ax.plot(ce["x"], ce["e"], "rx", markersize=10, label=f"counterexample (Vdot = {ce['vdot']:.3g})")
            if argmax:
                ax.plot(argmax["x"], argmax["e"], "k^", label="max V1dot on the manifold")
            ax.set_xlim(*box.x)
            ax.set_ylim(*box.e)  # type: ignore[union-attr]
            ax.set_xlabel("x (m)")
            ax.set_ylabel("e (m)")
            ax.set_title(f"{self.problem.law} on y = {self.problem.path}: {self.status}")
        if ax.get_legend_handles_labels()[0]:
            ax.legend(loc="best", fontsize="small")
        return ax


def _path_summary(r: VerificationResult) -> str:
    c, m, rc = r.composite, r.manifold, r.reaching
    p, s = r.problem, r.sampling
    box = p.box.to_dict()
    lines = [
        f"verify {p.law} on y = {p.path}: k = {p.params.get('k')}, eta = {p.params.get('eta')}, "
        f"eps = {p.params.get('eps')}, mu = {p.params['mu']}, v_a = {p.airspeed:g} m/s, "
        f"wind {p.wind_speed:g} m/s toward {p.wind_direction_deg:g} deg",
        f"  box: x {box['x']}, e {box['e']}, chi {[round(v, 3) for v in box['chi_deg']]} deg; "
        f"{s.samples} {s.design} samples (seed {s.seed})",
        f"  Theorem 1 (composite V = e^2/2 + mu chi~^2/2): {c.status}; max Vdot = {c.max_vdot:.6g}, "
        f"{c.violations} of {c.samples} samples with Vdot > 0",
    ]
    ce = c.counterexample
    if ce:
        lines.append(
            f"    counterexample: x = {ce['x']:.4f}, y = {ce['y']:.4f}, chi = {ce['chi_deg']:.3f} deg "
            f"(e = {ce['e']:.4f} m, chi~ = {ce['chi_tilde_deg']:.3f} deg): Vdot = {ce['vdot']:.6g} "
            f"= e*edot {ce['e_edot']:.6g} + mu*V2dot {ce['mu_v2dot']:.6g}"
        )
    lines.append("    region: no certified sublevel set of V")
    lines.append(f"  Proposition 1 (V1dot on chi = chi_d): {m.status} ({m.proof}); max sampled V1dot = {m.max_vdot:.6g}")
    cert = m.certificate
    if cert:
        lines.append(f"    interval certificate on |e| >= {cert.e_min:g} m: {cert.status} ({cert.boxes} boxes)")
    lines.append(f"  reaching condition: {rc.status} ({rc.proof}); max sampled residual {rc.max_abs_residual_sampled:.3g} rad/s")
    lines.append(f"  cascade (convergence): {r.cascade.status if r.cascade is not None else None}")
    if r.montecarlo:
        mc = r.montecarlo.to_dict()
        lines.append(
            f"  Monte Carlo: {mc['settled']} of {mc['cases']} starts settled within {mc['duration_s']:g} s"
            + (
                f"; settling time median {mc['settling_time_quantiles_s']['p50']:.3f} s, max {mc['settling_time_quantiles_s']['p100']:.3f} s"
                if mc["settling_time_quantiles_s"]
                else ""
            )
        )
    lines += ["", r.verdict]
    return "\n".join(lines)


#: The name of the direction in the summary: s (the sign of phi) on implicit curves, d (of travel) on parametric ones.
_DIRECTION_SYMBOL = {"implicit": "s"}


def _curve_summary(r: VerificationResult) -> str:
    p, m, c, s = r.problem, r.manifold, r.composite, r.sampling
    box = p.box.to_dict()
    lines = [
        f"verify {p.law} on {p.path} ({p.kind}, {_DIRECTION_SYMBOL.get(p.kind or '', 'd')} = {p.direction:+d}): "
        f"k = {p.params.get('k')}, eta = {p.params.get('eta')}, eps = {p.params.get('eps')}, mu = {p.params['mu']}, "
        f"v_a = {p.airspeed:g} m/s, wind {p.wind_speed:g} m/s toward {p.wind_direction_deg:g} deg",
        f"  box: x {box['x']}, y {box['y']}, chi {[round(v, 3) for v in box['chi_deg']]} deg; "
        f"{s.samples} Sobol samples per check (seed {s.seed})",
        f"  Proposition 1 (V1 = {m.lyapunov_function} on chi = chi_d): {m.status}; max V1dot = {_g(m.max_vdot)} "
        f"over {m.samples_checked} samples outside the guard regions",
    ]
    e2 = r.manifold_e2
    if e2 is not None:
        region = e2.violation_region or {}
        lines.append(
            f"  e^2/2 (normalised e) on chi = chi_d: {e2.status}; {e2.violations} violations"
            + (f" within x {region.get('x_range')}, y {region.get('y_range')}" if e2.violations else "")
        )
    lines.append(f"  composite V = V1 + mu chi~^2/2 over (x, y, chi): {c.status}; max Vdot = {_g(c.max_vdot)}")
    lines.append(f"  reaching: {r.reaching.status}")
    for region in r.guards.regions if r.guards is not None else []:
        lines.append(f"  excluded: {region['name']}: {region['manifold_samples']} + {region['composite_samples']} samples")
    lines += ["", r.verdict]
    return "\n".join(lines)


def _g(value: float | None) -> str:
    """``value`` as ``:.6g``, as the summary always printed it (a missing value as ``nan``)."""
    return f"{math.nan if value is None else value:.6g}"


def verdict_text(
    composite: CompositeClaim, manifold: ManifoldClaim, reaching: ReachingClaim, cascade: CascadeClaim, mc: dict[str, Any] | None, mu: float
) -> str:
    """What holds and what does not on an explicit path, in a few sentences, each from the computed claims (``mc``: the Monte Carlo JSON).

    Parameters
    ----------
    composite
        Theorem 1's claim (its counterexample, the bound for every μ, the run from the counterexample).
    manifold
        Proposition 1's claim.
    reaching
        The reaching condition's claim.
    cascade
        The cascade argument.
    mc
        The Monte Carlo result's ``to_dict()``, or None when no runs were flown.
    mu
        The weight μ of V (compared with the local threshold).

    Returns
    -------
    str
        One line per claim, Theorem 1's first.

    Examples
    --------
    >>> from acvf_design.analysis.verify import verify, VerifyOptions
    >>> from acvf_design.analysis.verify.claims import verdict_text
    >>> r = verify("10*sin(0.05*x)", options=VerifyOptions(samples=256, refine=False, certify=False, run_duration=0))
    >>> text = verdict_text(r.composite, r.manifold, r.reaching, r.cascade, None, mu=1.0)
    >>> text == r.verdict, text.splitlines()[-1][:30]
    (True, 'Proven (the cascade): chi~ ent')
    """
    lines = [_theorem1_text(composite, mu)]
    threshold = composite.local_mu_threshold
    if threshold:
        side = "below" if mu <= threshold else "above"
        lines.append(
            f"Near the origin the quadratic part of Vdot is negative definite only for mu > {threshold:.4g} (linearisation, sampled along "
            f"the path); mu = {mu:g} is {side} it. No sublevel set of V is certified."
        )
    lines.append(_reaching_text(reaching))
    lines.append(_manifold_text(manifold))
    lines.append(_cascade_text(cascade))
    if mc:
        lines.append(
            f"Monte Carlo: {mc['settled']} of {mc['cases']} random starts in the box settled (|e| <= 0.2 m) within {mc['duration_s']:g} s."
        )
    return "\n".join(lines)


def _theorem1_text(composite: CompositeClaim, mu: float) -> str:
    ce = composite.counterexample
    if not ce:
        return f"Theorem 1's composite Vdot: no violation in {composite.samples} samples (sampled; not a proof)."
    proven = (
        "its sign proven with interval arithmetic"
        if ce["proven_by_interval_arithmetic"]
        else "its sign not proven with interval arithmetic"
    )
    parts = [
        f"The step Vdot < 0 of Theorem 1's proof fails: Vdot = {ce['vdot']:.6g} > 0 at x = {ce['x']:.4f} m, y = {ce['y']:.4f} m, "
        f"chi = {ce['chi_deg']:.3f} deg (e = {ce['e']:.4f} m, chi~ = {ce['chi_tilde_deg']:.3f} deg), {proven}; "
        f"{composite.violations} of {composite.samples} samples have Vdot > 0. There e*edot = {ce['e_edot']:.6g} > 0 (off the "
        f"manifold; on it at the same (x, e) V1dot = {ce['v1dot_manifold_same_x_e']:.6g}) and mu*V2dot = {ce['mu_v2dot']:.6g} does not compensate."
    ]
    w = composite.any_mu
    if w and w.bound_applies and w.proven_by_interval_arithmetic:
        assert w.vdot_interval is not None
        parts.append(
            f"V = V1 + mu V2 is a Lyapunov function for no mu: Vdot >= e (v_a - v_w) - mu eta pi > 0 at chi = chi_t - pi/2 once "
            f"e > mu eta pi/(v_a - v_w) = {w.e_threshold_m:.4g} m for mu = {mu:g} (at e = {w.point['e']:.4g} m, x = {w.point['x']:.4g} m "
            f"Vdot is in [{w.vdot_interval[0]:.6g}, {w.vdot_interval[1]:.6g}])."
        )
    run = composite.run_from_counterexample
    if run:
        if run.settled:
            outcome = f"settles (|e| <= 0.2 m) at t = {run.settling_time_s:.3g} s"
        else:
            outcome = f"has not settled after {run.duration_s:g} s (final |e| = {abs(run.final_error_m):.3g} m)"
        rise = (
            f"V rises first, from {run.v_start:.4g} to {run.v_max:.4g} at t = {run.t_v_max_s:.3g} s"
            if run.v_rises_first
            else "V does not rise"
        )
        parts.append(
            f"The theorem's conclusion is {'not refuted' if run.settled else 'not shown by this run'}: the run from the counterexample "
            f"state {outcome}; {rise}."
        )
    return " ".join(parts)


def _reaching_text(reaching: ReachingClaim) -> str:
    if reaching.status == "certified":
        return f"Reaching condition: proven ({reaching.proof}) for {reaching.scope}: {reaching.claim.split(': ', 1)[1]}."
    proof = reaching.field_proof or {}
    why = f"the proof along the vector field is {proof.get('status')}: {proof.get('reason', '')}"
    residual, n = reaching.max_abs_residual_sampled, reaching.samples
    if reaching.status == "counterexample":
        return (
            f"Reaching condition: counterexample: d chi~/dt differs from -eta switch(chi~/eps) by up to {residual:.3g} rad/s over "
            f"{n} samples ({why})."
        )
    return f"Reaching condition: no violation in {n} samples (max residual {residual:.3g} rad/s; sampled, not a proof; {why})."


def _manifold_text(manifold: ManifoldClaim) -> str:
    status, proof = manifold.status, manifold.proof
    sym = manifold.symbolic_proof or {}
    if status == "certified" and proof == "symbolic":
        return (
            f"Proposition 1: proven symbolically: V1dot on chi = chi_d is -|e| q(x) (1 - exp(-k|e|)) v_g(chi_d) with q(x) = {sym['factor']} > 0 "
            f"and v_g >= v_a - v_w > 0, so V1dot < 0 for {manifold.scope}."
        )
    sym_text = f"the symbolic proof is {sym.get('status')} ({sym.get('reason', '')})"
    cert = manifold.certificate
    if status == "certified":
        assert cert is not None
        return f"Proposition 1: certified with interval arithmetic ({cert.boxes} boxes) on {manifold.scope}; {sym_text}."
    if status == "counterexample" and manifold.violations:
        return f"Proposition 1: counterexample: V1dot > 0 on the manifold at {manifold.violations} of {manifold.samples} samples."
    if status == "counterexample":
        return f"Proposition 1: counterexample: the interval certificate proves V1dot > 0 at a point of the box; {sym_text}."
    if status == "undecided":
        assert cert is not None
        return f"Proposition 1: undecided: the interval certificate spent its budget ({cert.boxes} boxes); {sym_text}."
    return f"Proposition 1: no violation in {manifold.samples} samples (max V1dot = {manifold.max_vdot:.3g}; sampled, not a proof); {sym_text}."


def _cascade_text(cascade: CascadeClaim) -> str:
    if cascade.status != "certified":
        return f"Convergence (the cascade argument): not proven here; it needs {cascade.reason or cascade.status}."
    decay = cascade.decay_rate_in_layer_per_s
    phase = (
        f"chi~ enters the boundary layer |chi~| <= eps within {cascade.time_to_boundary_layer_s:.4g} s and then decays exponentially at rate {decay:.4g} /s"
        if decay is not None
        else f"chi~ reaches 0 within {cascade.time_to_boundary_layer_s:.4g} s and stays there"
    )
    return (
        f"Proven (the cascade): {phase}; e^2 decreases whenever |e| > -ln(1 - c|chi~|)/k with c = {cascade.iss_constant_per_rad:.4g} /rad "
        f"(an ISS gain of the e-subsystem), and |chi~| < 1/c = {cascade.chi_tilde_iss_threshold_rad:.4g} rad from "
        f"t = {cascade.time_to_iss_region_s:.4g} s on; so e -> 0 and chi~ -> 0 from every start ({cascade.scope})."
    )


def curve_verdict(
    manifold: ManifoldClaim,
    manifold_e2: NormalisedErrorClaim | None,
    composite: CompositeClaim,
    reaching: ReachingClaim,
    guards: GuardRegions,
) -> str:
    """What holds and what does not on a curve, in a few sentences (the excluded guard regions named).

    Parameters
    ----------
    manifold
        Proposition 1's claim with the curve's V₁.
    manifold_e2
        Implicit curves: the normalised e²/2 beside it, else None.
    composite
        Theorem 1's composite claim.
    reaching
        The reaching condition's claim.
    guards
        The excluded guard regions (those that excluded manifold samples are named).

    Returns
    -------
    str
        One line per claim, Proposition 1's first.

    Examples
    --------
    >>> from acvf_design.analysis.verify import verify, VerifyOptions
    >>> from acvf_design.analysis.verify.claims import curve_verdict
    >>> r = verify("implicit: x**2 + y**2 - 2500", options=VerifyOptions(samples=256))
    >>> text = curve_verdict(r.manifold, r.manifold_e2, r.composite, r.reaching, r.guards)
    >>> text == r.verdict, text.splitlines()[0][:40]
    (True, 'Proposition 1 with V1 = phi^2/2: no viol')
    """
    names = "; ".join(f"{r['name']} ({r['manifold_samples']} samples)" for r in guards.regions if r["manifold_samples"])
    lines = [
        f"Proposition 1 with V1 = {manifold.lyapunov_function}: "
        + (
            f"counterexample: V1 grows on the manifold at {manifold.violations} of {manifold.samples_checked} samples"
            if manifold.violations
            else f"no violation in {manifold.samples_checked} samples"
        )
        + (f", excluding {names}" if names else ", nothing excluded")
        + " (sampled; not a proof)."
    ]
    if manifold_e2 is not None:
        if manifold_e2.violations:
            r = manifold_e2.violation_region or {}
            lines.append(
                f"e^2/2 with the normalised error is not a Lyapunov function here: it grows on the manifold at {manifold_e2.violations} samples "
                f"within x in [{r['x_range'][0]:.3g}, {r['x_range'][1]:.3g}], y in [{r['y_range'][0]:.3g}, {r['y_range'][1]:.3g}] m."
            )
        else:
            lines.append("e^2/2 with the normalised error also decreased at every sample here (it is not a Lyapunov function in general).")
    ce = composite.counterexample
    if ce:
        lines.append(
            f"The step Vdot < 0 of Theorem 1's proof fails here as on explicit paths: Vdot = {ce['vdot']:.6g} > 0 at x = {ce['x']:.4f}, "
            f"y = {ce['y']:.4f}, chi = {ce['chi_deg']:.3f} deg ({composite.violations} of {composite.samples_checked} samples); "
            "that does not refute convergence."
        )
    else:
        lines.append(f"Composite Vdot: no violation in {composite.samples_checked} samples (sampled; not a proof).")
    residual = reaching.max_abs_residual_sampled
    lines.append(
        f"Reaching condition: {'residual above 1e-6 rad/s' if residual > 1e-6 else 'holds at every sample'} "
        f"(max residual {residual:.3g} rad/s over {reaching.samples_checked} samples; sampled, not a proof)."
    )
    return "\n".join(lines)


__all__ = [
    "CURVE",
    "EXPLICIT",
    "LAG_FAILS",
    "LAG_HOLDS",
    "LAG_NOT_SHOWN",
    "LAG_PREMISE",
    "LAG_VERDICTS",
    "CascadeClaim",
    "CompositeClaim",
    "GuardRegions",
    "LagClaim",
    "LagSection",
    "ManifoldClaim",
    "NormalisedErrorClaim",
    "Problem",
    "ReachingClaim",
    "Sampling",
    "VerificationResult",
    "curve_verdict",
    "verdict_text",
]
