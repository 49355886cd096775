"""Verification of a sliding-mode law on an explicit path y = f(x): the checks run over a box in (x, e, chi).

Samples are placed at ``y = f(x) - e`` with the ground speed from the wind triangle. One pass over
the samples feeds every sampled check (:mod:`acvf_design.analysis.verify.checks`, the region's
:class:`~acvf_design.analysis.verify.region.RegionCheck`); then the counterexample search refines the
worst samples with IPOPT and checks them in interval arithmetic (the closed loop is flown from the
counterexample, and the bound that holds for every μ is evaluated), the region estimate is finished (an
estimate: no sublevel set is certified), Proposition 1 is proven symbolically (else certified with
interval branch-and-bound on the box), the reaching condition is proven along the vector field, the
cascade argument is checked, and Monte Carlo starts are flown.

With a roll lag (``Model.lagged``) every check above is run on the model without it
(:func:`~acvf_design.analysis.verify.evaluate.without_lag`: its proofs are about τ = 0), the Monte Carlo
starts fly the lag, and :func:`lag_section` says which claims hold for the lagged model, from samples
of (x, e, χ, φ) and runs of the lagged closed loop from them.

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
    LAG_FAILS,
    LAG_HOLDS,
    LAG_NOT_SHOWN,
    LAG_PREMISE,
    CompositeClaim,
    LagClaim,
    LagSection,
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
from acvf_design.analysis.verify.evaluate import LaggedPathEvaluator, PathEvaluator, lag_model_dict, point_dict, without_lag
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
    lagged = model if model.lagged else None
    if lagged is not None and lagged.a_max is not None:
        raise ParameterError(
            "verify takes a roll lag or a_max, not both (the course rate of a lagged bank is not clipped here): drop --a-max"
        )
    model = without_lag(model)  # the (x, e, chi) proofs and samples are about tau = 0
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
    flown = lagged or model  # the Monte Carlo starts fly the lag (wings level)
    mc = _montecarlo(derivation, resolved, flown, box, o.montecarlo_cases, o.montecarlo_duration, o.montecarlo_dt, o.seed + 1, progress)
    t_mc = time.perf_counter() - t_mc

    verdict = verdict_text(composite, manifold, reaching, cascade, mc.to_dict() if mc is not None else None, mu)
    lag = None
    if lagged is not None:
        t_lag = time.perf_counter()
        lag = lag_section(derivation, resolved, lagged, box, o, manifold, cascade, progress)
        lag.montecarlo = (
            "the Monte Carlo starts above flew the lagged model, wings level (phi = 0) at the start" if mc is not None else None
        )
        verdict = "\n".join([verdict, *lag.lines()])
        t_lag = time.perf_counter() - t_lag
    timing = {
        "total": time.perf_counter() - started,
        "sampling": t_sample,
        "refinement": t_refine,
        "certificate": t_cert,
        "montecarlo": t_mc,
        "samples_per_s": total / t_sample if t_sample > 0 else None,
    }
    if lag is not None:
        timing["lag"] = t_lag
    return VerificationResult(
        problem=_problem(derivation, resolved, lagged or model, box),
        sampling=_sampling(o.design, o.seed, samples, total, chunk),
        composite=composite,
        manifold=manifold,
        reaching=reaching,
        cascade=cascade,
        montecarlo=mc,
        lag=lag,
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
        roll_tau_s=model.roll_tau if model.lagged else None,
        roll_rate_limit_deg_s=None if model.roll_rate_limit is None else math.degrees(model.roll_rate_limit),
        roll_delay_s=model.roll_delay if model.lagged else None,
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


# --- the roll-lagged model ---------------------------------------------------------------------------


#: Largest |dχ̃/dt + η switch(χ̃/ε)| (rad/s) that still counts as the reaching identity holding (the τ = 0 check's).
REACHING_RESIDUAL = 1e-6


def lag_section(
    derivation: Derivation,
    params: Mapping[str, float],
    model: Model,
    box: Box,
    options: VerifyOptions,
    manifold: ManifoldClaim,
    cascade: Any,
    progress: bool = False,
) -> LagSection:
    """Which claims hold for the roll-lagged model: samples of (x, e, chi, phi) and runs of the lagged loop from them.

    - Proposition 1 (V̇₁ < 0 on χ = χ_d) involves e, ė and χ_d, not the course rate: the τ = 0 result
      (``manifold``) carries over as stated, though the lagged loop does not stay on χ = χ_d;
    - the reaching condition (18) and Theorem 1's composite V̇ < 0 are sampled along the bank's course rate
      (:class:`~acvf_design.analysis.verify.evaluate.LaggedPathEvaluator`) over the box with φ in
      :func:`~acvf_design.analysis.sampling.bank_range`; the sample farthest from each is the counterexample;
    - the cascade needs the reaching identity (its premise): not shown;
    - ``options.montecarlo_cases`` runs of the lagged closed loop from Sobol starts in (x, e, χ, φ) (the
      delay's state d = φ: the bank held) for ``options.montecarlo_duration`` s: the claim is that each
      settles within the band by then, and an unsettled run is its counterexample.

    Parameters
    ----------
    derivation
        The proposed (or proposed-sign) law derived on an explicit path.
    params
        The resolved law parameters, with ``mu``.
    model
        The lagged model (``model.lagged``).
    box
        The (x, e, chi) box; the bank side is added.
    options
        The verification's settings (samples, seed, chunk, backend, the Monte Carlo cases, horizon and step).
    manifold
        The τ = 0 Proposition 1 claim.
    cascade
        The τ = 0 cascade claim.
    progress
        Show a progress bar of the runs on stderr (when it is a terminal).

    Returns
    -------
    LagSection
        One :class:`~acvf_design.analysis.verify.claims.LagClaim` per claim.

    Examples
    --------
    >>> from acvf_design.analysis.verify import VerifyOptions, verify
    >>> from acvf_design.sim.model import Model
    >>> options = VerifyOptions(samples=256, refine=False, certify=False, run_duration=0)
    >>> r = verify("10*sin(0.05*x)", model=Model(roll_tau=0.5), options=options)
    >>> r.lag.verdicts
    {'manifold': 'holds', 'reaching': 'fails', 'composite': 'fails', 'cascade': 'not_shown', 'convergence': 'not_shown'}
    """
    from acvf_design.analysis.sampling import bank_range

    sm_law = _sliding_mode(derivation)
    mu, gain = params["mu"], params[sm_law.gain_name]
    bank = bank_range(model)
    bounds = [*box.bounds(), bank]
    evaluator = LaggedPathEvaluator(derivation, params, model, options.backend, options.samples)
    worst_v = worst_r = -math.inf
    point_v = point_r = None
    bad_v = bad_r = 0
    for points in sobol_chunks(bounds, options.samples, options.chunk_for(curve=False), options.seed):
        out = evaluator(points[:, 0], points[:, 1], points[:, 2], points[:, 3])
        excess = out["vdot"] - path_composite_limit(out, mu, gain)
        residual = np.abs(out["rate_correction"])
        bad_v += int(np.sum(excess > 0))
        bad_r += int(np.sum(residual > REACHING_RESIDUAL))
        i, j = int(np.nanargmax(out["vdot"])), int(np.nanargmax(residual))
        if out["vdot"][i] > worst_v:
            worst_v, point_v = float(out["vdot"][i]), points[i]
        if residual[j] > worst_r:
            worst_r, point_r = float(residual[j]), points[j]
    n = options.samples
    switch_text = "sat(chi~/eps)" if sm_law.switching == "sat" else "sign(chi~)"
    reaching = LagClaim(
        claim=f"(18) with the lag: d chi~/dt = -eta {switch_text} along the bank's course rate",
        verdict=LAG_FAILS if bad_r else LAG_HOLDS,
        how=(
            f"sampled over (x, e, chi, phi): at {bad_r} of {n} samples d chi~/dt differs from it by more than {REACHING_RESIDUAL:g} rad/s "
            f"(up to {worst_r:.3g} rad/s): the bank, not the command, sets the course rate"
            if bad_r
            else f"sampled over (x, e, chi, phi): within {REACHING_RESIDUAL:g} rad/s at every one of {n} samples (not a proof)"
        ),
        samples=n,
        violations=bad_r,
        counterexample=_lag_point(evaluator, point_r, ("chi_tilde_dot", "rate_correction")) if bad_r else None,
    )
    composite = LagClaim(
        claim="Theorem 1's proof step with the lag: Vdot < 0 for (e, chi~) != 0, V = e^2/2 + mu chi~^2/2, chi following the bank",
        verdict=LAG_FAILS if bad_v else LAG_HOLDS,
        how=(
            f"sampled over (x, e, chi, phi): Vdot above its tolerance at {bad_v} of {n} samples (up to {worst_v:.6g} m^2/s; floating point)"
            if bad_v
            else f"sampled over (x, e, chi, phi): no violation in {n} samples (not a proof)"
        ),
        samples=n,
        violations=bad_v,
        counterexample=_lag_point(evaluator, point_v, ("vdot", "e_dot", "chi_tilde_dot")) if bad_v else None,
    )
    return LagSection(
        model=lag_model_dict(model),
        premise=LAG_PREMISE,
        kinematic_results=(
            "the proofs and (x, e, chi) samples above are about the tau = 0 model (the same airspeed, wind and bank limit; "
            "eq. (3)); for the lagged model:"
        ),
        manifold=_lag_manifold(manifold),
        reaching=reaching,
        composite=composite,
        cascade=LagClaim(
            claim="the cascade: every start converges",
            verdict=LAG_NOT_SHOWN,
            how=f"its premise, the reaching identity, fails with the lag (the tau = 0 cascade is {cascade.status})",
        ),
        convergence=_lagged_runs(derivation, params, model, box, bank, options, progress),
        sampling={
            "design": "sobol",
            "seed": options.seed,
            "samples": n,
            "dimensions": ["x", "e", "chi", "phi"],
            "phi_deg": [math.degrees(v) for v in bank],
            "runs": options.montecarlo_cases,
            "run_duration_s": options.montecarlo_duration,
            "run_dt_s": options.montecarlo_dt,
            "run_seed": options.seed + 2,
            "run_delay_state": "d = phi at the start (the bank held)",
        },
    )


def _lag_point(evaluator: LaggedPathEvaluator, point: Any, keys: tuple[str, ...]) -> dict[str, float]:
    """A lagged sample as a counterexample record: where it is (angles in degrees too) and ``keys`` there."""
    ev = evaluator.point(*(float(v) for v in point))
    record = point_dict(ev)
    record.update(phi=ev["phi"], phi_deg=math.degrees(ev["phi"]))
    record.update({key: ev[key] for key in keys})
    if "rate_correction" in keys:  # the rate (18) asks for: the commanded one, -eta switch by the reaching identity
        record["chi_tilde_dot_commanded"] = ev["chi_tilde_dot"] - ev["rate_correction"]
    return record


def _lag_manifold(manifold: ManifoldClaim) -> LagClaim:
    """Proposition 1 with the lag: the τ = 0 result, which involves no course rate, as it stands."""
    claim = "Proposition 1 with the lag: V1dot = e edot < 0 on chi = chi_d for e != 0"
    caveat = "; the lagged loop does not stay on chi = chi_d (the reaching condition fails), so it no longer gives convergence"
    if manifold.status == STATUS_CERTIFIED:
        return LagClaim(
            claim=claim, verdict=LAG_HOLDS, how=f"the tau = 0 {manifold.proof} proof: V1dot on chi = chi_d involves no bank{caveat}"
        )
    if manifold.status == STATUS_COUNTEREXAMPLE:
        return LagClaim(
            claim=claim, verdict=LAG_FAILS, how="the tau = 0 counterexample (it involves no bank)", counterexample=manifold.argmax
        )
    if manifold.status == STATUS_NO_VIOLATION:
        return LagClaim(
            claim=claim, verdict=LAG_HOLDS, how=f"sampled at tau = 0, not a proof (V1dot on chi = chi_d involves no bank){caveat}"
        )
    return LagClaim(claim=claim, verdict=LAG_NOT_SHOWN, how=f"the tau = 0 check is {manifold.status}")


def _lagged_runs(
    derivation: Derivation, params: Mapping[str, float], model: Model, box: Box, bank: tuple[float, float], o: VerifyOptions, progress: bool
) -> LagClaim:
    """Runs of the lagged closed loop from Sobol starts in (x, e, chi, phi): does each settle within the band by the horizon?"""
    from acvf_design.analysis.sobol import sobol_box
    from acvf_design.sim.loop import ClosedLoop
    from acvf_design.sim.metrics import SETTLING_BAND, MetricTracker

    claim = f"every start (x, e, chi, phi) in the box settles within {SETTLING_BAND:g} m by {o.montecarlo_duration:g} s (the lagged loop)"
    n = o.montecarlo_cases
    if not n:
        return LagClaim(claim=claim, verdict=LAG_NOT_SHOWN, how="no runs flown (Monte Carlo cases = 0)")
    points = sobol_box(n, [*box.bounds(), bank], o.seed + 2)
    f = derivation.spec.evaluate(points[:, 0])["f"]
    state = [points[:, 0].copy(), f - points[:, 1], points[:, 2].copy(), np.zeros(n)]
    loop = ClosedLoop(derivation, model, {k: v for k, v in params.items() if k in derivation.program.param_names})
    loop.phi, loop.delay_state = points[:, 3].copy(), points[:, 3].copy()  # a steady bank: the delay's state at it
    dt = o.montecarlo_dt
    n_steps = int(round(o.montecarlo_duration / dt))
    tracker = MetricTracker(n, SETTLING_BAND)
    alive = np.ones(n, dtype=bool)
    bar = progress_bar(n_steps, progress, desc="lagged runs", unit="steps")
    with np.errstate(all="ignore"):
        for i in range(n_steps + 1):
            if i < n_steps:
                new_state, terms = loop.step(state, dt)
            else:
                _, terms = loop.rhs(*state[:3])
            alive &= np.isfinite(terms["e"]) & np.isfinite(terms["a_u"])
            tracker.update(i * dt, np.where(alive, terms["e"], np.inf), np.where(alive, terms["a_u"], 0.0))
            if i < n_steps:
                state = [np.where(alive, new, old) for new, old in zip(new_state, state, strict=True)]
                bar.update(1)
    bar.close()
    metrics = tracker.results(state[3])
    settled = np.array([m.settled for m in metrics]) & alive
    finals = np.array([abs(m.final_error_m) for m in metrics])
    how = f"simulated (RK4, dt = {dt:g} s, not a proof): {int(settled.sum())} of {n} runs settle"
    if settled.all():
        times = [m.settling_time_s for m in metrics]
        return LagClaim(claim=claim, verdict=LAG_HOLDS, how=f"{how}, the last at {max(times):.3g} s", samples=n, violations=0)
    worst = int(np.argmax(np.where(settled, -np.inf, np.where(alive, finals, np.inf))))
    x, e, chi, phi = (float(v) for v in points[worst])
    counterexample = {
        "x": x,
        "y": float(f[worst] - e),
        "e": e,
        "chi_deg": math.degrees(chi),
        "phi_deg": math.degrees(phi),
        "final_error_m": float(metrics[worst].final_error_m) if alive[worst] else None,
        "finite": bool(alive[worst]),
    }
    if alive[worst]:
        how += f"; the worst ends {abs(metrics[worst].final_error_m):.3g} m from the path"
    return LagClaim(claim=claim, verdict=LAG_FAILS, how=how, samples=n, violations=int(n - settled.sum()), counterexample=counterexample)


__all__ = ["lag_section", "run_explicit"]
