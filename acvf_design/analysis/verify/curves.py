"""Stability verification on implicit and parametric curves: V₁ sampled over (x, y), named guard regions excluded.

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

**Excluded, and named** (never silently): the guard regions of :mod:`acvf_design.analysis.verify.guards`.
Points on the curve itself (``e = 0``, where V̇₁ = 0) are counted, not violations.

**Placement of the projection state.** For a parametric curve the program's ``w_prev`` input is the
true closest parameter of each sample (:func:`acvf_design.geometry.parametric.project_points`), so the program's
warm branch starts at the global closest point; its ``w_star`` is then checked against it.

Statuses are empirical: ``no_violation_sampled`` or ``counterexample``, with the counts beside them
(``samples_checked``, ``violations``) and the scope "outside the guard regions"; nothing here is a proof.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from acvf_design.analysis.boxes import CurveBox
from acvf_design.analysis.sobol import sobol_chunks
from acvf_design.analysis.verify.checks import CompositeCheck, ManifoldCheck, ReachingCheck
from acvf_design.analysis.verify.common import (
    MAX_SAMPLES,
    curve_composite_limit,
    progress_bar,
    require_budget,
    require_verified_law,
    threshold,
    versions,
    whole,
)
from acvf_design.analysis.verify.curve_result import CurveVerificationResult, curve_sections
from acvf_design.analysis.verify.evaluate import CurveEvaluator
from acvf_design.analysis.verify.guards import classify, grad_norm, guard_regions
from acvf_design.errors import ParameterError
from acvf_design.laws import Law, SlidingModeLaw
from acvf_design.laws.derive import Derivation, derive
from acvf_design.paths import PathSpec, parse_path
from acvf_design.sim.model import Model

#: Default number of samples of each check.
DEFAULT_CURVE_SAMPLES = 2**14
#: Samples evaluated at once.
CURVE_CHUNK = 2**13

#: What one sampling pass does with each chunk: (points, x, y, chi, w, out, keep, excluded) -> None.
Consume = Callable[[np.ndarray, np.ndarray, np.ndarray, np.ndarray, Any, Mapping[str, np.ndarray], np.ndarray, np.ndarray], None]


def _resolve(path: PathSpec | str | Derivation, law: Law | str, direction: str | int | None) -> Derivation:
    if isinstance(path, Derivation):
        derivation = path
    else:
        spec = parse_path(path, direction=direction) if isinstance(path, str) else path
        derivation = derive(spec, law)
    if not derivation.spec.is_curve:
        raise ParameterError(f"verify_curve takes implicit and parametric curves; '{derivation.spec.text}' is {derivation.spec.kind}")
    require_verified_law(derivation.law)
    if not isinstance(derivation.law, SlidingModeLaw):
        raise ParameterError(
            f"law {derivation.law.name!r} is not a vector-field sliding-mode law; verification needs its manifold and V (e.g. --law proposed)"
        )
    return derivation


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


def verify_curve(
    path: PathSpec | str | Derivation,
    law: Law | str = "proposed",
    params: Mapping[str, float] | None = None,
    model: Model | None = None,
    box: CurveBox | None = None,
    *,
    direction: str | int | None = None,
    samples: int = DEFAULT_CURVE_SAMPLES,
    seed: int = 0,
    chunk: int = CURVE_CHUNK,
    progress: bool = False,
    keep_points: int = 0,
    max_samples: int = MAX_SAMPLES,
) -> CurveVerificationResult:
    """Sample Proposition 1's V₁ (``phi²/2`` or ``e²/2``), the composite V̇ and the reaching condition on a curve.

    Parameters
    ----------
    path
        An implicit or parametric curve (text, :class:`PathSpec` or :class:`Derivation`).
    law
        A sliding-mode law (``"proposed"`` or ``"proposed-sign"``).
    params
        Law parameters and ``mu``.
    model
        Airspeed and wind (default 10 m/s, 5 m/s toward 30°).
    box
        The (x, y, chi) box (default :meth:`CurveBox.around` the traced curve, every course).
    direction
        ``"ccw"``/``"cw"`` when ``path`` is text.
    samples
        Sobol samples of the (x, y) manifold check and, separately, of the (x, y, chi) composite check.
    keep_points
        Keep up to this many manifold sample points of each kind (violations of V₁, of the normalised
        e²/2, excluded ones) in :attr:`CurveVerificationResult.points`, for figures.

    Raises
    ------
    ParameterError
        For an explicit path, a law without a manifold, bad gains or sample counts.
    """
    started = time.perf_counter()
    derivation = _resolve(path, law, direction)
    model = model or Model()
    box = box or CurveBox.around(derivation.spec)
    resolved = derivation.analysis.resolve(params or {})
    samples, chunk = whole("samples", samples), whole("chunk", chunk)
    require_budget("samples", 2 * samples, max_samples, "raise max_samples (--max-samples) to run it anyway")
    ev = CurveEvaluator(derivation, resolved, model)
    checks = _CurveChecks(derivation, ev, resolved, keep_points)
    bar = progress_bar(2 * samples, progress)
    sampler = _CurvePass(derivation, ev, chunk, bar)
    t_manifold = time.perf_counter()
    region_manifold = sampler.run([box.x, box.y], samples, seed, checks.on_manifold, checks.manifold_chunk)
    t_manifold = time.perf_counter() - t_manifold
    t_composite = time.perf_counter()
    region_composite = sampler.run([box.x, box.y, box.chi], samples, seed + 1, lambda points, x, y, w: points[:, 2], checks.composite_chunk)
    bar.close()
    t_composite = time.perf_counter() - t_composite
    sections = curve_sections(
        derivation, resolved, model, box, samples, chunk, seed,
        checks.v1.finish(), checks.e2.finish() if checks.phi_squared else None, checks.composite.finish(), checks.reaching.finish(),
        checks.projection.gap if checks.projection is not None else None, guard_regions(derivation), region_manifold, region_composite,
    )  # fmt: skip
    timing = {"total": time.perf_counter() - started, "manifold": t_manifold, "composite": t_composite}
    return CurveVerificationResult(**sections, timing=timing, versions=versions(), points=checks.kept_points())


__all__ = ["CURVE_CHUNK", "DEFAULT_CURVE_SAMPLES", "verify_curve"]
