"""Verification of a sliding-mode law on an explicit path y = f(x): the checks run over a box in (x, e, chi).

Samples are placed at ``y = f(x) - e`` with the ground speed from the wind triangle. One pass over
the samples feeds every sampled check (:mod:`acvf_design.analysis.verify.checks`, the region's
:class:`~acvf_design.analysis.verify.region.RegionCheck`); then the counterexample search refines the
worst samples with IPOPT and checks them in interval arithmetic (the closed loop is flown from the
counterexample, and the bound that holds for every μ is evaluated), the region estimate is finished (an
estimate: no sublevel set is certified), Proposition 1 is proven symbolically (else certified with
interval branch-and-bound on the box), the reaching condition is proven along the vector field, the
cascade argument is checked, and Monte Carlo starts are flown.

Statuses are one of :class:`~acvf_design.analysis.verify.violations.Status` — ``counterexample``,
``no_violation_sampled`` (empirical), ``certified`` (with ``proof``: symbolic or interval, and its
``scope``), ``undecided``, ``not_attempted`` — with the counts beside them. The top-level ``status`` is
Theorem 1's composite claim, on explicit paths and curves alike; ``statuses`` has every check's.
"""

from __future__ import annotations

import math
import time
from collections.abc import Iterator, Mapping
from typing import TYPE_CHECKING, Any

import numpy as np

from acvf_design.analysis.boxes import Box
from acvf_design.analysis.sobol import sobol_chunks
from acvf_design.analysis.verify.cascade import cascade_section, grad_norm_bound, local_mu_threshold
from acvf_design.analysis.verify.checks import CompositeCheck, ManifoldCheck, ReachingCheck
from acvf_design.analysis.verify.claims import (
    CompositeClaim,
    ManifoldClaim,
    Problem,
    ReachingClaim,
    Sampling,
    VerificationResult,
    verdict_text,
)
from acvf_design.analysis.verify.counterexample import (
    RUN_DT_S,
    Counterexample,
    CounterexampleSearch,
    Refiner,
    any_mu_witness,
    run_from_counterexample,
)
from acvf_design.analysis.verify.evaluate import PathEvaluator
from acvf_design.analysis.verify.options import VerifyOptions, grid_size, progress_bar, require_verified_law
from acvf_design.analysis.verify.region import RegionCheck, RegionEstimate
from acvf_design.analysis.verify.symbolic import (
    IntervalCertificate,
    ManifoldCertificate,
    composite_expression,
    manifold_sign_proof,
    param_symbols,
    reaching_field_proof,
    reaching_identity,
    require_explicit,
)
from acvf_design.analysis.verify.violations import (
    STATUS_CERTIFIED,
    STATUS_COUNTEREXAMPLE,
    STATUS_NO_VIOLATION,
    STATUS_UNDECIDED,
    TOLERANCE,
    path_composite_limit,
    sampled_status,
    threshold,
)
from acvf_design.errors import ParameterError
from acvf_design.laws import SlidingModeLaw
from acvf_design.laws.derive import Derivation
from acvf_design.paths.domain import check_defined
from acvf_design.sim.model import Model

if TYPE_CHECKING:
    from acvf_design.analysis.montecarlo import MonteCarloResult


def design_chunks(design: str, n: int, chunk: int, box: Box, seed: int) -> Iterator[np.ndarray]:
    """Points of the sampling design, ``chunk`` at a time, each an ``(m, 3)`` array of (x, e, chi) in the box."""
    if design == "sobol":
        yield from sobol_chunks(box.bounds(), n, chunk, seed)
        return
    per_axis = grid_size(n)
    axes = [np.linspace(a, b, per_axis) for a, b in box.bounds()]
    total = per_axis**3
    for start in range(0, total, chunk):
        idx = np.arange(start, min(total, start + chunk))
        i, j, k = np.unravel_index(idx, (per_axis,) * 3)
        yield np.column_stack([axes[0][i], axes[1][j], axes[2][k]])


class _PathChecks:
    """The sampled checks of an explicit path, fed by one pass over the samples."""

    def __init__(self, law: SlidingModeLaw, resolved: Mapping[str, float], box: Box, worst: int, e_min: float) -> None:
        self.mu, self.gain = resolved["mu"], resolved[law.gain_name]
        self.composite = CompositeCheck(worst, dims=3)
        self.manifold = ManifoldCheck(e_min=e_min, top=True, dims=3)
        self.reaching = ReachingCheck(law, self.gain, resolved.get("eps"))
        self.region = RegionCheck(box, self.mu, self.gain, worst)

    def update(self, points: np.ndarray, out: Mapping[str, np.ndarray]) -> None:
        e = points[:, 1]
        chi_tilde = out["chi_tilde"]
        bad = self.composite.update(out["vdot"], path_composite_limit(out, self.mu, self.gain), points=points)
        self.region.update(points, e, chi_tilde, out["chi_d"], bad)
        # V1dot > 0 is a violation on the manifold of an explicit path (no tolerance: threshold of a zero size)
        self.manifold.update(out["v1dot_manifold"], threshold(0.0), points=points, abs_e=np.abs(e))
        self.reaching.update(chi_tilde, out["chi_tilde_dot"], out["v2dot"])


def run_explicit(
    derivation: Derivation, params: Mapping[str, float] | None, model: Model | None, box: Box | None, options: VerifyOptions, progress: bool
) -> VerificationResult:
    """Verify Proposition 1, the reaching condition (18) and Theorem 1 of a derived law on an explicit path.

    The arguments are those of :func:`acvf_design.analysis.verify.verify` (which parses text and
    derives the law); ``derivation`` must be of a sliding-mode law on y = f(x).

    Parameters
    ----------
    derivation
        The proposed (or proposed-sign) law derived on an explicit path y = f(x).
    params
        Law parameters and ``mu``; None for the defaults.
    model
        Airspeed, wind and turn limits; None for ``Model()``.
    box
        The (x, e, chi) :class:`~acvf_design.analysis.boxes.Box`; None for ``Box()``.
    options
        The settings (:class:`~acvf_design.analysis.verify.VerifyOptions`); a curve-only setting is refused.
    progress
        Show progress bars on stderr (when it is a terminal).

    Returns
    -------
    VerificationResult
        The composite, manifold, reaching and cascade claims, the Monte Carlo runs and the verdict.

    Raises
    ------
    ParameterError
        For a law other than the proposed ones, a curve, bad gains, too many samples or a setting explicit
        paths do not use.
    PathDomainError
        Where the path or the closed loop is undefined in the box.

    Examples
    --------
    >>> from acvf_design.analysis.verify import VerifyOptions
    >>> from acvf_design.analysis.verify.explicit import run_explicit
    >>> from acvf_design.laws.derive import derive
    >>> options = VerifyOptions(samples=256, refine=False, certify=False, run_duration=0)
    >>> result = run_explicit(derive("10*sin(0.05*x)"), None, None, None, options, progress=False)
    >>> result.statuses
    {'composite': 'counterexample', 'manifold': 'certified', 'reaching': 'certified', 'cascade': 'certified'}
    """
    started = time.perf_counter()
    sm_law = _sliding_mode(derivation)
    require_explicit(derivation)
    model = model or Model()
    box = box or Box()
    resolved = derivation.analysis.resolve(params or {})
    options.check_for(curve=False)
    o = options
    samples, chunk, total = o.samples, o.chunk_for(curve=False), o.total_samples(curve=False)
    mu, gain, eps = resolved["mu"], resolved[sm_law.gain_name], resolved.get("eps")
    check_domain(derivation, box)
    evaluator = PathEvaluator(derivation, resolved, model, o.backend, total)

    checks = _PathChecks(sm_law, resolved, box, o.worst, o.e_min)
    bar = progress_bar(total, progress)
    t_sample = time.perf_counter()
    for points in design_chunks(o.design, samples, chunk, box, o.seed):
        checks.update(points, evaluator(points[:, 0], points[:, 1], points[:, 2]))
        bar.update(points.shape[0])
    bar.close()
    t_sample = time.perf_counter() - t_sample

    t_refine = time.perf_counter()
    refiner = Refiner(derivation, resolved, model, box) if o.refine else None
    composite_expr = composite_expression(derivation, model)
    constants = param_symbols(derivation, resolved)
    composite_samples = checks.composite.finish()
    found = CounterexampleSearch(evaluator, refiner, composite_expr, constants, mu, gain).finish(composite_samples)
    region = checks.region.finish(evaluator, refiner, composite_expr, constants)
    t_refine = time.perf_counter() - t_refine
    local = local_mu_threshold(derivation, resolved, model, box)
    composite = _composite_claim(composite_samples, found, region, local, sm_law)
    composite.any_mu = any_mu_witness(evaluator, sm_law, resolved, model, box, composite_expr, constants)
    ce = composite.counterexample
    composite.run_from_counterexample = (
        run_from_counterexample(derivation, resolved, model, ce, o.run_duration, RUN_DT_S) if ce and o.run_duration > 0 else None
    )

    t_cert = time.perf_counter()
    sign_proof = manifold_sign_proof(derivation)
    certificate = None
    if o.certify and sign_proof["status"] != STATUS_CERTIFIED:
        certificate = IntervalCertificate(derivation, resolved, model, box, o.e_min, o.max_boxes).finish()
    t_cert = time.perf_counter() - t_cert
    manifold = _manifold_claim(checks.manifold, evaluator, sign_proof, certificate, o.e_min, resolved, model, box)
    field_proof = reaching_field_proof(derivation, model)
    reaching = _reaching_claim(checks.reaching, sm_law, field_proof, reaching_identity(derivation), total)
    cascade = cascade_section(sm_law, gain, eps, model, box, local, field_proof, sign_proof, grad_norm_bound(derivation, box.x))

    t_mc = time.perf_counter()
    mc = _montecarlo(derivation, resolved, model, box, o.montecarlo_cases, o.montecarlo_duration, o.montecarlo_dt, o.seed + 1, progress)
    t_mc = time.perf_counter() - t_mc

    verdict = verdict_text(composite, manifold, reaching, cascade, mc.to_dict() if mc is not None else None, mu)
    timing = {
        "total": time.perf_counter() - started,
        "sampling": t_sample,
        "refinement": t_refine,
        "certificate": t_cert,
        "montecarlo": t_mc,
        "samples_per_s": total / t_sample if t_sample > 0 else None,
    }
    return VerificationResult(
        problem=_problem(derivation, resolved, model, box),
        sampling=_sampling(o.design, o.seed, samples, total, chunk),
        composite=composite,
        manifold=manifold,
        reaching=reaching,
        cascade=cascade,
        montecarlo=mc,
        verdict=verdict,
        timing=timing,
    )


def _problem(derivation: Derivation, resolved: Mapping[str, float], model: Model, box: Box) -> Problem:
    """What was verified: path, law, gains, airspeed, wind and box."""
    return Problem(
        path=derivation.spec.text,
        path_description=derivation.spec.describe(),
        law=derivation.law.name,
        params=dict(resolved),
        airspeed=model.airspeed,
        wind_speed=model.wind_speed,
        wind_direction_deg=math.degrees(model.wind_direction),
        a_max=model.a_max,
        bank_limit_deg=None if model.bank_limit is None else math.degrees(model.bank_limit),
        course_rate="the model's course_rate (eq. (3), clipped by a_max / the bank limit where set)",
        box=box,
    )


def _sampling(design: str, seed: int, samples: int, total: int, chunk: int) -> Sampling:
    """The design, the samples evaluated (a grid's cube) and their placement at y = f(x) − e."""
    return Sampling(
        design=design,
        scrambled=design == "sobol",
        seed=seed,
        samples=total,
        chunk=chunk,
        dimensions=["x", "e", "chi"],
        placement="y = f(x) - e; v_g from the wind triangle along chi",
        note="Sobol balance properties are exact only for powers of two" if design == "sobol" and total & (total - 1) else None,
        per_axis=grid_size(samples) if design == "grid" else None,
    )


def _sliding_mode(derivation: Derivation) -> SlidingModeLaw:
    """The derivation's law, which must be one whose Lyapunov analysis is the paper's (proposed or proposed-sign)."""
    require_verified_law(derivation.law)
    if not isinstance(derivation.law, SlidingModeLaw):
        raise ParameterError(
            f"law {derivation.law.name!r} is not a vector-field sliding-mode law; verification needs its manifold and V (e.g. --law proposed)"
        )
    return derivation.law


def check_domain(derivation: Derivation, box: Box) -> None:
    """Refuse a path that is undefined (a pole, a non-finite value) over the box's x-range, naming x (:func:`~acvf_design.paths.domain.check_defined`)."""
    check_defined(derivation.spec, box.x[0], box.x[1])


def _composite_claim(
    samples: Any, found: Counterexample, region: RegionEstimate, local: dict[str, Any], law: SlidingModeLaw
) -> CompositeClaim:
    """Theorem 1's claim from the samples and the counterexample search."""
    total = samples.samples
    return CompositeClaim(
        claim="Theorem 1's proof step: Vdot < 0 for (e, chi~) != 0 with V = e^2/2 + mu chi~^2/2 (eq. 21)",
        status=STATUS_COUNTEREXAMPLE if found.counterexample else STATUS_NO_VIOLATION,
        proof="sampled, the worst samples refined with IPOPT, the counterexample's Vdot enclosed in interval arithmetic",
        scope="the sampled (x, e, chi) box",
        samples=total,
        violations=samples.violations,
        violation_fraction=samples.violations / total,
        max_vdot=found.max_vdot,
        max_vdot_sampled=found.max_vdot_sampled,
        argmax=found.argmax,
        counterexample=found.counterexample,
        worst_samples=found.worst_samples,
        refinements=found.refinements,
        region=region,
        local_mu_threshold=local["threshold"] if law.switching == "sat" else None,
        local_analysis=local,
        tolerance=f"Vdot > {TOLERANCE:g} x (|e|(v_g + |edot|) + mu|chi~|(eta + |d chi~/dt|)) counts as a violation",
    )


def _manifold_claim(
    check: ManifoldCheck,
    evaluator: PathEvaluator,
    sign_proof: dict[str, Any],
    certificate: ManifoldCertificate | None,
    e_min: float,
    params: Mapping[str, float],
    model: Model,
    box: Box,
) -> ManifoldClaim:
    """Proposition 1's claim: the symbolic sign proof, else the interval certificate (its scope named), and the samples."""
    result = check.finish()
    assert result.top_point is not None
    v1_point = evaluator.point(*result.top_point)
    cert_status = certificate.status if certificate is not None else None
    if result.violations > 0:
        status, proof, scope = STATUS_COUNTEREXAMPLE, "sampled", "the sampled (x, e) box"
    elif sign_proof["status"] == STATUS_CERTIFIED:
        status, proof, scope = STATUS_CERTIFIED, "symbolic", sign_proof["scope"]
    elif cert_status == STATUS_CERTIFIED:
        status, proof = STATUS_CERTIFIED, "interval"
        scope = (
            f"x in [{box.x[0]:g}, {box.x[1]:g}] m, {e_min:g} <= |e| <= {max(abs(box.e[0]), abs(box.e[1])):g} m within the box, "
            f"k = {params.get('k')}, v_a = {model.airspeed:g} m/s, wind {model.wind_speed:g} m/s toward {math.degrees(model.wind_direction):g} deg"
        )
    elif cert_status == STATUS_COUNTEREXAMPLE:
        status, proof, scope = STATUS_COUNTEREXAMPLE, "interval (a point with V1dot > 0 proven)", "the box"
    elif cert_status == STATUS_UNDECIDED:
        status, proof, scope = STATUS_UNDECIDED, "interval (budget spent)", "none"
    else:
        status, proof, scope = STATUS_NO_VIOLATION, "sampled", "the sampled (x, e) box"
    return ManifoldClaim(
        claim="Proposition 1: V1dot = e edot < 0 on the manifold chi = chi_d for e != 0 (eq. 10)",
        status=status,
        proof=proof,
        scope=scope,
        symbolic_proof=sign_proof,
        samples=result.samples,
        violations=result.violations,
        max_vdot=result.max_rate,
        max_vdot_abs_e_ge_e_min=result.max_rate_far if math.isfinite(result.max_rate_far) else None,
        e_min=e_min,
        argmax={
            "x": v1_point["x"],
            "y": v1_point["y"],
            "e": v1_point["e"],
            "chi_d": v1_point["chi_d"],
            "chi_d_deg": math.degrees(v1_point["chi_d"]),
        },
        certificate=certificate,
    )


def _reaching_claim(
    check: ReachingCheck, law: SlidingModeLaw, field_proof: dict[str, Any], program_identity: bool, total: int
) -> ReachingClaim:
    """The reaching condition: the proof along the vector field, the program's own identity, the sampled residuals of (18)."""
    result = check.finish()
    if law.switching == "sat":
        note = (
            "(18) Vdot2 <= -eta|chi~| is the sign law's; under sat it holds for |chi~| >= eps and inside the boundary layer "
            "Vdot2 = -(eta/eps) chi~^2 > -eta|chi~|: reaching the layer takes at most (pi - eps)/eta s, then chi~ decays exponentially. "
            "The paper's (24) writes -(mu eta/eps)|chi~| for |chi~| >= eps; the correct term is -mu eta |chi~| (equal at eps = 1)."
        )
    else:
        note = "(18) holds with equality: Vdot2 = -eta|chi~|, so chi~ reaches 0 within |chi~(0)|/eta <= pi/eta s."
    residual = result.max_abs_rate_residual
    switch_text = "sat(chi~/eps)" if law.switching == "sat" else "sign(chi~)"
    if field_proof["status"] == STATUS_CERTIFIED:
        status, proof, scope = STATUS_CERTIFIED, "symbolic (along the closed-loop vector field)", field_proof["scope"]
    else:
        status, proof, scope = sampled_status(int(residual > 1e-6)), "sampled", "the sampled (x, e, chi) box"
    return ReachingClaim(
        claim=f"(18) as the law realises it: d chi~/dt = -eta {switch_text}, so Vdot2 = -eta chi~ {switch_text}",
        status=status,
        proof=proof,
        scope=scope,
        field_proof=field_proof,
        symbolic_identity=field_proof["status"] == STATUS_CERTIFIED,
        program_identity=program_identity,
        samples=total,
        max_abs_residual_sampled=residual,
        max_abs_vdot2_residual_sampled=result.max_abs_v2dot_residual,
        literal_18_violations=result.literal_violations,
        literal_18_holds_in_samples=result.literal_violations == 0,
        max_vdot2_plus_eta_abs_chi_tilde_outside_layer=result.max_outside_layer if math.isfinite(result.max_outside_layer) else None,
        note=note,
    )


def _montecarlo(
    derivation: Derivation,
    params: Mapping[str, float],
    model: Model,
    box: Box,
    cases: int,
    duration: float,
    dt: float,
    seed: int,
    progress: bool,
) -> MonteCarloResult | None:
    """The Monte Carlo check: ``cases`` closed-loop runs from Sobol starts in the box (None when ``cases`` is 0)."""
    if not cases:
        return None
    from acvf_design.analysis.montecarlo import monte_carlo

    bar = progress_bar(100, progress, desc="monte carlo", unit="%")

    def step(i: int, n_steps: int) -> None:
        bar.update(int(100 * i / max(n_steps, 1)) - bar.n)

    mc = monte_carlo(derivation, params, model, box, n=cases, duration=duration, dt=dt, seed=seed, progress=step)
    bar.close()
    return mc


__all__ = ["run_explicit"]
