"""Verification on implicit and parametric curves: V₁ sampled over the plane (x, y), named guard regions excluded.

The explicit-path verification (:mod:`acvf_design.analysis.verify.explicit`) samples a box in (x, e, χ)
with ``y = f(x) - e``; a curve has no such chart, so here the box is over the plane, (x, y) for the
manifold check and (x, y, χ) for the composite one. Every quantity comes from the derivation's analysis
program (:attr:`acvf_design.laws.derive.Derivation.analysis`), and the checks are the explicit path's
(:mod:`acvf_design.analysis.verify.checks`), fed with ``keep`` = outside the guard regions.

**Which V₁** (``docs/curves.md`` §1–2, :func:`acvf_design.laws.derive.lyapunov_v1`):

- implicit curves with the normalised error ``e = s phi/|grad phi|``: ``V₁ = phi²/2``, with
  ``d/dt(phi²/2) = phi grad(phi)·v = -|phi| |grad phi| v_g (1 - exp(-k|e|)) < 0`` on the manifold
  ``chi = chi_d`` wherever ``phi != 0`` and ``grad phi != 0`` ("Proposition 1, generalised"). The normalised
  ``e²/2`` is sampled beside it, to show where it is *not* a Lyapunov function (near a saddle of phi
  its rate has the curvature term ``-e v_g grad(phi)ᵀ H c/|grad phi|²`` and can be positive);
- parametric curves (closest point): ``V₁ = e²/2`` with ``e_dot = v_g sin(chi_t - chi)``.

**Excluded, and named** (never silently): the guard regions (:func:`guard_regions`). For implicit curves:
the discs around each critical point of phi and the gradient floor (the program's ``guard`` output). For
parametric curves: the evolute band ``1 - kappa e < delta`` (the program's ``guard``) and the medial axis,
where the closest point is not unique (a second local minimum of the distance within
:data:`MEDIAL_TOLERANCE_M` of the first, found on the curve's trace samples). Points on the curve itself
(``e = 0``, where V̇₁ = 0) are counted, not violations.

**Placement of the projection state.** For a parametric curve the program's ``w_prev`` input is the
true closest parameter of each sample (:func:`acvf_design.geometry.parametric.project_points`), so the program's
warm branch starts at the global closest point; its ``w_star`` is then checked against it.

Statuses are empirical: ``no_violation_sampled`` or ``counterexample``, with the counts beside them
(``samples_checked``, ``violations``) and the scope "outside the guard regions"; nothing here is a proof.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from acvf_design.analysis.boxes import CurveBox
from acvf_design.analysis.sobol import sobol_chunks
from acvf_design.analysis.verify.checks import (
    CompositeCheck,
    CompositeSamples,
    ManifoldCheck,
    ManifoldSamples,
    ReachingCheck,
    ReachingSamples,
)
from acvf_design.analysis.verify.claims import (
    CURVE,
    LAG_FAILS,
    LAG_HOLDS,
    LAG_NOT_SHOWN,
    LAG_PREMISE,
    CompositeClaim,
    GuardRegions,
    LagClaim,
    LagSection,
    ManifoldClaim,
    NormalisedErrorClaim,
    Problem,
    ReachingClaim,
    Sampling,
    VerificationResult,
    curve_verdict,
)
from acvf_design.analysis.verify.evaluate import CurveEvaluator, lag_model_dict, without_lag
from acvf_design.analysis.verify.options import VerifyOptions, progress_bar, require_verified_law
from acvf_design.analysis.verify.violations import curve_composite_limit, sampled_status, threshold
from acvf_design.codegen.load import load_function
from acvf_design.errors import ParameterError
from acvf_design.laws import SlidingModeLaw
from acvf_design.laws.derive import Derivation
from acvf_design.paths import PathSpec
from acvf_design.sim.model import Model

#: The closest point is not unique (medial axis) where a second local minimum of the distance is within this of the first (m).
MEDIAL_TOLERANCE_M = 0.05


def medial_axis_mask(spec: PathSpec, x: np.ndarray, y: np.ndarray, tolerance: float = MEDIAL_TOLERANCE_M) -> np.ndarray:
    """True where the closest point of a parametric curve is not unique (to ``tolerance`` m): the medial axis.

    On the curve's trace samples the distance from each point has local minima along the curve; the point is
    on the medial axis when the second smallest of them is within ``tolerance`` of the smallest (local
    minima next to the smallest one, within a hundredth of the samples, are the same one).

    Parameters
    ----------
    spec
        A parametric curve (its trace is searched).
    x, y
        The points (m), arrays of one shape.
    tolerance
        How close (m) the second local minimum of the distance must come to the smallest.

    Returns
    -------
    numpy.ndarray
        A boolean array of the shape of ``x``.

    Examples
    --------
    >>> import numpy as np
    >>> from acvf_design.analysis.verify import medial_axis_mask
    >>> from acvf_design.paths import parse_path
    >>> ellipse = parse_path("parametric: 80*cos(t), 40*sin(t); t in [0, 2*pi]")
    >>> medial_axis_mask(ellipse, np.array([0.0, 30.0, 70.0, 0.0]), np.array([0.0, 0.0, 0.0, 20.0])).tolist()
    [True, True, False, False]
    """
    trace = spec.trace
    pts = trace.points
    m = len(pts)
    closed = bool(trace.closed)
    out = np.zeros(np.shape(x), dtype=bool).ravel()
    xs, ys = np.ravel(x), np.ravel(y)
    near = max(2, m // 100)
    for start in range(0, xs.size, 256):
        sl = slice(start, start + 256)
        d = np.hypot(pts[None, :, 0] - xs[sl, None], pts[None, :, 1] - ys[sl, None])
        if closed:
            prev, nxt = np.roll(d, 1, axis=1), np.roll(d, -1, axis=1)
        else:
            prev = np.concatenate([np.full((d.shape[0], 1), np.inf), d[:, :-1]], axis=1)
            nxt = np.concatenate([d[:, 1:], np.full((d.shape[0], 1), np.inf)], axis=1)
        local = (d <= prev) & (d <= nxt)
        best = np.argmin(d, axis=1)
        j = np.arange(m)[None, :]
        gap = np.abs(j - best[:, None])
        if closed:
            gap = np.minimum(gap, m - gap)
        others = np.where(local & (gap > near), d, np.inf)
        second = np.min(others, axis=1)
        out[sl] = second - d[np.arange(d.shape[0]), best] <= tolerance
    return out.reshape(np.shape(x))


def guard_regions(derivation: Derivation) -> list[dict[str, Any]]:
    """The named guard regions of the curve (what the checks exclude)."""
    spec = derivation.spec
    if spec.has_level_set:
        geom = derivation.geometry
        regions = [
            {
                "name": f"guard disc r = {p.guard_radius_m:g} m around the {p.kind} of phi at ({p.x:g}, {p.y:g})",
                "x": p.x,
                "y": p.y,
                "radius_m": p.guard_radius_m,
            }
            for p in geom.critical.points  # type: ignore[attr-defined]
            if p.guard_radius_m > 0
        ]
        regions.append({"name": "gradient floor (|grad phi| below 1e-3 of its minimum on the curve, or not finite)"})
        return regions
    return [
        {"name": "evolute band (1 - kappa e < delta = 0.05 at the closest point: the projection is singular, the law holds course)"},
        {"name": f"medial axis (closest point not unique to {MEDIAL_TOLERANCE_M:g} m)"},
    ]


def classify(derivation: Derivation, out: Mapping[str, np.ndarray], x: np.ndarray, y: np.ndarray) -> list[np.ndarray]:
    """One mask per named guard region (in :func:`guard_regions` order)."""
    spec = derivation.spec
    guard = np.asarray(out["guard"]) > 0.5
    if spec.has_level_set:
        masks = []
        claimed = np.zeros_like(guard)
        for p in derivation.geometry.critical.points:  # type: ignore[attr-defined]
            if p.guard_radius_m > 0:
                disc = guard & (np.hypot(x - p.x, y - p.y) < p.guard_radius_m)
                masks.append(disc)
                claimed |= disc
        masks.append(guard & ~claimed)
        return masks
    return [guard, medial_axis_mask(spec, x, y) & ~guard]


def grad_norm(derivation: Derivation, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """|grad phi| at (x, y) (implicit curves)."""
    from acvf_design.symbols import x as sx
    from acvf_design.symbols import y as sy

    cache = derivation.__dict__.setdefault("_grad_fn", {})
    if "fn" not in cache:
        cache["fn"] = load_function({"g": derivation.geometry.grad_norm}, (sx, sy))
    with np.errstate(all="ignore"):
        return np.broadcast_to(np.asarray(cache["fn"](x, y)["g"], dtype=float), np.shape(x))


#: What one sampling pass does with each chunk: (points, x, y, chi, w, out, keep, excluded) -> None.
Consume = Callable[[np.ndarray, np.ndarray, np.ndarray, np.ndarray, Any, Mapping[str, np.ndarray], np.ndarray, np.ndarray], None]


def _sliding_mode(derivation: Derivation) -> SlidingModeLaw:
    """The derivation's law, which must be a sliding-mode law whose Lyapunov analysis is the paper's, on a curve."""
    if not derivation.spec.is_curve:
        raise ParameterError(f"the curve checks take implicit and parametric curves; '{derivation.spec.text}' is {derivation.spec.kind}")
    require_verified_law(derivation.law)
    if not isinstance(derivation.law, SlidingModeLaw):
        raise ParameterError(
            f"law {derivation.law.name!r} is not a vector-field sliding-mode law; verification needs its manifold and V (e.g. --law proposed)"
        )
    return derivation.law


class _CurvePass:
    """One Sobol pass over a box of a curve: evaluate each chunk, count it into the guard regions, hand it on."""

    def __init__(self, derivation: Derivation, ev: CurveEvaluator, chunk: int, bar: Any) -> None:
        self.derivation, self.ev, self.chunk, self.bar = derivation, ev, chunk, bar
        self.n_regions = len(guard_regions(derivation))

    def run(
        self, bounds: list[tuple[float, float]], samples: int, seed: int, place: Callable[..., np.ndarray], consume: Consume
    ) -> list[int]:
        """Sample ``bounds``; ``place(points, x, y, w)`` gives the course of each sample. Returns the samples in each guard region."""
        counts = [0] * self.n_regions
        for points in sobol_chunks(bounds, samples, self.chunk, seed):
            x, y = points[:, 0], points[:, 1]
            w = self.ev.projection(x, y)
            chi = place(points, x, y, w)
            out = self.ev(x, y, chi, w)
            excluded = np.zeros_like(x, dtype=bool)
            for i, mask in enumerate(classify(self.derivation, out, x, y)):
                counts[i] += int(np.count_nonzero(mask))
                excluded |= mask
            consume(points, x, y, chi, w, out, ~excluded, excluded)
            self.bar.update(points.shape[0])
        return counts


class _ProjectionCheck:
    """Largest gap between the program's closest parameter ``w_star`` and the true one (parametric curves)."""

    def __init__(self, spec: Any) -> None:
        from acvf_design.geometry.parametric import ParametricGeometry

        self.closed = bool(spec.closed)
        self.span = ParametricGeometry(spec).span
        self.gap = 0.0

    def update(self, w_star: np.ndarray, w: np.ndarray, keep: np.ndarray) -> None:
        diff = np.asarray(w_star) - w
        if self.closed:
            diff = diff - self.span * np.round(diff / self.span)
        self.gap = max(self.gap, float(np.max(np.abs(np.where(keep, diff, 0.0)))))


class _CurveChecks:
    """The checks of a curve: V₁ and the normalised e²/2 on the manifold over (x, y); the composite and reaching over (x, y, chi)."""

    def __init__(self, derivation: Derivation, ev: CurveEvaluator, resolved: Mapping[str, float], keep_points: int) -> None:
        law = derivation.law
        assert isinstance(law, SlidingModeLaw)
        self.derivation, self.ev, self.keep_points = derivation, ev, keep_points
        self.mu, self.gain = resolved["mu"], resolved[law.gain_name]
        self.phi_squared = derivation.lyapunov_function == "phi^2/2"
        self.v1 = ManifoldCheck(peak=True, extent=True, level_set=True)
        self.e2 = ManifoldCheck(extent=True)
        self.projection = _ProjectionCheck(derivation.spec) if derivation.spec.has_projection_state else None
        self.kept: dict[str, list[np.ndarray]] = {"v1_violations": [], "e2_violations": [], "excluded": []}
        self.composite = CompositeCheck(peak=True)
        self.reaching = ReachingCheck(law, self.gain, resolved.get("eps"))

    def on_manifold(self, points: np.ndarray, x: np.ndarray, y: np.ndarray, w: Any) -> np.ndarray:
        """The course chi_d of each sample (placing it on the manifold)."""
        return np.asarray(self.ev(x, y, np.zeros_like(x), w)["chi_tilde"]) * -1.0  # chi = 0: chi_tilde = wrap(0 - chi_d)

    def manifold_chunk(self, points, x, y, chi_d, w, out, keep, excluded) -> None:  # type: ignore[no-untyped-def]
        """Feed one chunk of manifold samples (``chi = chi_d``) to the V₁ and e²/2 checks."""
        e = np.asarray(out["e"])
        v_g = self.ev.ground_speed(chi_d)
        if self.phi_squared:
            grad = grad_norm(self.derivation, x, y)
            scale = np.abs(self.derivation.spec.direction * e * grad) * grad * v_g
        else:
            scale = np.abs(e) * v_g
        record = lambda i: {"x": float(x[i]), "y": float(y[i]), "e": float(e[i]), "chi_d_deg": math.degrees(float(chi_d[i]))}  # noqa: E731
        bad_v1 = self.v1.update(np.asarray(out["v1dot_manifold"]), threshold(scale), keep=keep, size=scale, xy=(x, y), record=record)
        bad_e2 = self.e2.update(np.asarray(out["e2dot_manifold"]), threshold(np.abs(e), v_g), keep=keep, xy=(x, y))
        if self.keep_points:
            for key, mask in (("v1_violations", bad_v1), ("e2_violations", bad_e2), ("excluded", excluded)):
                have = sum(len(a) for a in self.kept[key])
                if have < self.keep_points:
                    self.kept[key].append(points[mask][: self.keep_points - have])
        if self.projection is not None:
            self.projection.update(out["w_star"], w, keep)

    def composite_chunk(self, points, x, y, chi, w, out, keep, excluded) -> None:  # type: ignore[no-untyped-def]
        """Feed one chunk of (x, y, chi) samples to the composite and reaching checks."""
        mu = self.mu
        vdot, chi_tilde, v2dot, chi_tilde_dot = (np.asarray(out[key]) for key in ("vdot", "chi_tilde", "v2dot", "chi_tilde_dot"))
        v1dot = vdot - mu * v2dot
        record = lambda i: {  # noqa: E731
            "x": float(x[i]),
            "y": float(y[i]),
            "chi": float(chi[i]),
            "chi_deg": math.degrees(float(chi[i])),
            "e": float(out["e"][i]),
            "chi_tilde_deg": math.degrees(float(chi_tilde[i])),
            "vdot": float(vdot[i]),
            "v1dot": float(v1dot[i]),
            "mu_v2dot": float(mu * v2dot[i]),
        }
        self.composite.update(vdot, curve_composite_limit(v1dot, chi_tilde, chi_tilde_dot, mu, self.gain), keep=keep, record=record)
        self.reaching.update(chi_tilde, chi_tilde_dot, v2dot, keep=keep)

    def kept_points(self) -> dict[str, np.ndarray]:
        """The kept manifold sample points of each kind, (n, 2) arrays."""
        return {key: np.vstack(value) if value else np.empty((0, 2)) for key, value in self.kept.items()}


def run_curve(
    derivation: Derivation,
    params: Mapping[str, float] | None,
    model: Model | None,
    box: CurveBox | None,
    options: VerifyOptions,
    progress: bool,
) -> VerificationResult:
    """Sample Proposition 1's V₁ (``phi²/2`` or ``e²/2``), the composite V̇ and the reaching condition on a curve.

    The arguments are those of :func:`acvf_design.analysis.verify.verify` (which parses text and derives
    the law); ``box`` defaults to :meth:`CurveBox.around` the traced curve, every course.

    Parameters
    ----------
    derivation
        The proposed (or proposed-sign) law derived on an implicit or parametric curve.
    params
        Law parameters and ``mu``; None for the defaults.
    model
        Airspeed, wind and turn limits; None for ``Model()``.
    box
        The (x, y, chi) :class:`~acvf_design.analysis.boxes.CurveBox`; None for the default around the curve.
    options
        The settings (:class:`~acvf_design.analysis.verify.VerifyOptions`): ``samples`` per check, ``seed``,
        ``chunk``, ``max_samples`` and ``keep_points``.
    progress
        Show a progress bar on stderr (when it is a terminal).

    Returns
    -------
    VerificationResult
        The manifold (and, on implicit curves, normalised e²/2), composite and reaching claims, the guard
        regions, the verdict and the kept sample points.

    Raises
    ------
    ParameterError
        For an explicit path, a law without a manifold, bad gains, too many samples, or a setting the
        curve checks do not use (:meth:`~acvf_design.analysis.verify.VerifyOptions.check_for`).

    Examples
    --------
    >>> from acvf_design.analysis.verify import VerifyOptions
    >>> from acvf_design.analysis.verify.planar import run_curve
    >>> from acvf_design.laws.derive import derive
    >>> result = run_curve(derive("implicit: x**2 + y**2 - 2500"), None, None, None, VerifyOptions(samples=256), progress=False)
    >>> result.manifold.status, result.guards.regions[0]["name"]
    ('no_violation_sampled', 'guard disc r = 2 m around the minimum of phi at (0, 0)')
    """
    started = time.perf_counter()
    _sliding_mode(derivation)
    model = model or Model()
    lagged = model if model.lagged else None
    model = without_lag(model)  # the curve checks are about tau = 0
    box = box or CurveBox.around(derivation.spec)
    resolved = derivation.analysis.resolve(params or {})
    options.check_for(curve=True)
    samples, chunk, seed = options.samples, options.chunk_for(curve=True), options.seed
    ev = CurveEvaluator(derivation, resolved, model)
    checks = _CurveChecks(derivation, ev, resolved, options.keep_points)
    bar = progress_bar(2 * samples, progress)
    sampler = _CurvePass(derivation, ev, chunk, bar)
    t_manifold = time.perf_counter()
    region_manifold = sampler.run([box.x, box.y], samples, seed, checks.on_manifold, checks.manifold_chunk)
    t_manifold = time.perf_counter() - t_manifold
    t_composite = time.perf_counter()
    region_composite = sampler.run([box.x, box.y, box.chi], samples, seed + 1, lambda points, x, y, w: points[:, 2], checks.composite_chunk)
    bar.close()
    t_composite = time.perf_counter() - t_composite
    claims = curve_claims(
        derivation, resolved, model, box, samples, chunk, seed,
        checks.v1.finish(), checks.e2.finish() if checks.phi_squared else None, checks.composite.finish(), checks.reaching.finish(),
        checks.projection.gap if checks.projection is not None else None, guard_regions(derivation), region_manifold, region_composite,
    )  # fmt: skip
    if lagged is not None:
        claims["lag"] = curve_lag_section(lagged, claims["manifold"])
        claims["verdict"] = "\n".join([claims["verdict"], *claims["lag"].lines()])
        problem = claims["problem"]
        problem.roll_tau_s, problem.roll_delay_s = lagged.roll_tau, lagged.roll_delay
        problem.roll_rate_limit_deg_s = None if lagged.roll_rate_limit is None else math.degrees(lagged.roll_rate_limit)
    timing = {"total": time.perf_counter() - started, "manifold": t_manifold, "composite": t_composite}
    return VerificationResult(**claims, timing=timing, points=checks.kept_points())


def curve_lag_section(model: Model, manifold: ManifoldClaim) -> LagSection:
    """What a curve's verification says for the roll-lagged model: Proposition 1 as sampled; the rest not shown.

    The curve checks are run on the model without the lag; Proposition 1 involves no course rate, so its
    samples read the same for the lagged model. The lagged closed loop itself is sampled and flown on
    explicit paths only (:func:`~acvf_design.analysis.verify.explicit.lag_section`).

    Parameters
    ----------
    model
        The lagged model.
    manifold
        The curve's Proposition 1 claim (sampled at τ = 0).

    Returns
    -------
    LagSection
        The section (chart ``curve``).

    Examples
    --------
    >>> from acvf_design.analysis.verify import VerifyOptions, verify
    >>> from acvf_design.sim.model import Model
    >>> r = verify("implicit: x**2 + y**2 - 2500", model=Model(roll_tau=0.5), options=VerifyOptions(samples=256))
    >>> r.lag.verdicts["manifold"], r.lag.verdicts["composite"]
    ('holds', 'not_shown')
    """
    claim = "Proposition 1 with the lag: V1 decreases on chi = chi_d"
    if manifold.violations:
        held = LagClaim(
            claim=claim, verdict=LAG_FAILS, how="the tau = 0 samples' counterexample (it involves no bank)", counterexample=manifold.argmax
        )
    else:
        held = LagClaim(claim=claim, verdict=LAG_HOLDS, how="sampled at tau = 0, not a proof (V1dot on chi = chi_d involves no bank)")
    elsewhere = "not sampled with the lag on curves (the lagged loop is sampled and flown on explicit paths y = f(x))"
    return LagSection(
        model=lag_model_dict(model),
        premise=LAG_PREMISE,
        kinematic_results="the samples above are about the tau = 0 model (the same airspeed, wind and bank limit; eq. (3)); for the lagged model:",
        manifold=held,
        reaching=LagClaim(claim="(18) with the lag", verdict=LAG_NOT_SHOWN, how=elsewhere),
        composite=LagClaim(claim="Theorem 1's composite Vdot < 0 with the lag", verdict=LAG_NOT_SHOWN, how=elsewhere),
        cascade=LagClaim(
            claim="the cascade: every start converges",
            verdict=LAG_NOT_SHOWN,
            how="no cascade argument on curves; its premise fails with the lag",
        ),
        convergence=LagClaim(claim="lagged runs settle", verdict=LAG_NOT_SHOWN, how=elsewhere),
        sampling={"dimensions": {"manifold": ["x", "y"]}, "bank": "not sampled"},
        chart=CURVE,
    )


def _finite(value: float) -> float | None:
    return value if math.isfinite(value) else None


def curve_claims(
    derivation: Derivation,
    params: Mapping[str, float],
    model: Model,
    box: CurveBox,
    samples: int,
    chunk: int,
    seed: int,
    v1: ManifoldSamples,
    e2: ManifoldSamples | None,
    composite: CompositeSamples,
    reaching: ReachingSamples,
    projection_gap: float | None,
    regions: Sequence[dict[str, Any]],
    region_manifold: Sequence[int],
    region_composite: Sequence[int],
) -> dict[str, Any]:
    """The claims of a curve's verification from its checks' results (keyword arguments of :class:`VerificationResult`)."""
    spec, law = derivation.spec, derivation.law
    assert isinstance(law, SlidingModeLaw)
    v1_name = derivation.lyapunov_function
    checked, c_checked = v1.checked, composite.checked
    manifold = ManifoldClaim(
        claim=f"Proposition 1, generalised: d/dt({v1_name}) < 0 on the manifold chi = chi_d wherever it is not 0"
        + (" (phi != 0, grad phi != 0)" if v1_name == "phi^2/2" else " (e != 0, off the evolute and the medial axis)"),
        lyapunov_function=v1_name,
        rate="phi grad(phi).v = -|phi| |grad phi| v_g (1 - exp(-k|e|))" if v1_name == "phi^2/2" else "e e_dot = -|e| v_g (1 - exp(-k|e|))",
        status=sampled_status(v1.violations),
        scope="the sampled (x, y) box outside the guard regions",
        samples=samples,
        samples_checked=checked,
        samples_on_curve=v1.on_level_set,
        violations=v1.violations,
        violation_region=v1.extent.to_dict() if v1.extent is not None else None,
        max_vdot=_finite(v1.peak_value),
        argmax=v1.peak_record,
        projection_check_max_abs_w_star_minus_true=projection_gap,
        chart=CURVE,
    )
    manifold_e2 = None
    if e2 is not None:
        manifold_e2 = NormalisedErrorClaim(
            claim="e^2/2 with the normalised e = s phi/|grad phi| decreases on the manifold (NOT claimed: shown for comparison)",
            lyapunov_function="e^2/2 (normalised e)",
            status=sampled_status(e2.violations),
            violations=e2.violations,
            violation_region=e2.extent.to_dict() if e2.extent is not None else None,
            max_vdot=_finite(e2.max_rate),
        )
    composite_claim = CompositeClaim(
        claim=f"Theorem 1 with V = {v1_name} + mu chi~^2/2: Vdot < 0 off (phi, chi~) = 0",
        status=sampled_status(composite.violations),
        scope="the sampled (x, y, chi) box outside the guard regions",
        samples=samples,
        samples_checked=c_checked,
        violations=composite.violations,
        max_vdot=_finite(composite.peak_value),
        counterexample=composite.peak_record if composite.violations else None,
        argmax=composite.peak_record,
        chart=CURVE,
    )
    switch_text = "sat(chi~/eps)" if law.switching == "sat" else "sign(chi~)"
    residual = reaching.max_abs_rate_residual
    reaching_claim = ReachingClaim(
        claim=f"d chi~/dt = -eta {switch_text} outside the guard regions (inside them the law holds course)",
        status=sampled_status(int(residual > 1e-6)),
        samples_checked=c_checked,
        max_abs_residual_sampled=residual,
        chart=CURVE,
    )
    guards = GuardRegions(
        regions=[
            {**region, "manifold_samples": region_manifold[i], "composite_samples": region_composite[i]} for i, region in enumerate(regions)
        ],
        excluded_fraction_manifold=(samples - checked) / samples,
        excluded_fraction_composite=(samples - c_checked) / samples,
    )
    problem = Problem(
        path=spec.text,
        path_description=spec.describe(),
        kind=spec.kind,
        direction=spec.direction,
        law=law.name,
        params=dict(params),
        airspeed=model.airspeed,
        wind_speed=model.wind_speed,
        wind_direction_deg=math.degrees(model.wind_direction),
        box=box,
        chart=CURVE,
    )
    sampling = Sampling(
        design="sobol",
        scrambled=True,
        seed=seed,
        samples=samples,
        chunk=chunk,
        dimensions={"manifold": ["x", "y"], "composite": ["x", "y", "chi"]},
        placement="chi = chi_d(x, y) on the manifold; v_g from the wind triangle"
        + ("; w_prev = the true closest parameter of each sample" if spec.has_projection_state else ""),
        note="Sobol balance properties are exact only for powers of two" if samples & (samples - 1) else None,
        chart=CURVE,
    )
    return {
        "problem": problem,
        "sampling": sampling,
        "manifold": manifold,
        "manifold_e2": manifold_e2,
        "composite": composite_claim,
        "reaching": reaching_claim,
        "guards": guards,
        "verdict": curve_verdict(manifold, manifold_e2, composite_claim, reaching_claim, guards),
    }


__all__ = ["MEDIAL_TOLERANCE_M", "curve_lag_section", "medial_axis_mask", "run_curve"]
