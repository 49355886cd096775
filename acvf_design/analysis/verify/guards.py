"""The named guard regions of a curve, excluded from its checks (never silently), and the size of V₁'s rate.

For implicit curves: the discs around each critical point of phi and the gradient floor (the program's
``guard`` output). For parametric curves: the evolute band ``1 - kappa e < delta`` (the program's
``guard``) and the medial axis, where the closest point is not unique (a second local minimum of the
distance within :data:`MEDIAL_TOLERANCE_M` of the first, found on the curve's trace samples).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from acvf_design.codegen.load import load_function
from acvf_design.laws.derive import Derivation
from acvf_design.paths import PathSpec

#: The closest point is not unique (medial axis) where a second local minimum of the distance is within this of the first (m).
MEDIAL_TOLERANCE_M = 0.05


def medial_axis_mask(spec: PathSpec, x: np.ndarray, y: np.ndarray, tolerance: float = MEDIAL_TOLERANCE_M) -> np.ndarray:
    """True where the closest point of a parametric curve is not unique (to ``tolerance`` m): the medial axis.

    On the 4000 trace samples the distance from each point has local minima along the curve; the point is
    on the medial axis when the second smallest of them is within ``tolerance`` of the smallest (local
    minima next to the smallest one, within a hundredth of the samples, are the same one).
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


__all__ = ["MEDIAL_TOLERANCE_M", "classify", "grad_norm", "guard_regions", "medial_axis_mask"]
