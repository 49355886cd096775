"""The sampled checks, one per claim: each takes chunks of evaluated samples, accumulates, and finishes to a typed result.

The same checks serve explicit paths (samples of (x, e, chi), every sample counts) and curves (samples
of (x, y) or (x, y, chi), the guard regions excluded through ``keep``):

- :class:`ManifoldCheck` — V̇₁ < 0 on the manifold χ = χ_d (Proposition 1; on curves also the
  normalised e²/2 shown beside V₁ = φ²/2);
- :class:`CompositeCheck` — V̇ < 0 for the composite V = V₁ + μχ̃²/2 (Theorem 1);
- :class:`ReachingCheck` — dχ̃/dt = −η·switch(χ̃/ε) and the literal reaching condition (18).

A sample violates a claim where its rate exceeds the claim's ``limit``
(:func:`acvf_design.analysis.verify.violations.threshold` of the size of its terms). Where the largest
value is tracked, :class:`TopK` keeps it with its sample point and :class:`Peak` with a record of the
sample; :class:`Extent` bounds the violations in (x, y).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from acvf_design.analysis.verify.symbolic import switch
from acvf_design.analysis.verify.violations import threshold
from acvf_design.laws import SlidingModeLaw


class TopK:
    """The ``k`` largest values seen so far, with their points (on a tie the later chunk wins).

    :attr:`values` holds them largest first, :attr:`points` the matching rows.

    Parameters
    ----------
    k
        How many to keep (0 or less: none).
    dims
        Coordinates per point.

    Examples
    --------
    >>> import numpy as np
    >>> from acvf_design.analysis.verify.checks import TopK
    >>> top = TopK(2, dims=1)
    >>> top.update(np.array([1.0, 5.0, 3.0]), np.array([[10.0], [50.0], [30.0]]))
    >>> top.update(np.array([4.0]), np.array([[40.0]]))
    >>> top.values.tolist(), top.points.ravel().tolist()
    ([5.0, 4.0], [50.0, 40.0])
    """

    def __init__(self, k: int, dims: int) -> None:
        self.k = k
        self.values = np.empty(0)
        self.points = np.empty((0, dims))

    def update(self, values: np.ndarray, points: np.ndarray) -> None:
        """Take the chunk ``values`` (one per row of ``points``) into account."""
        if self.k <= 0 or values.size == 0:
            return
        take = min(self.k, values.size)
        idx = np.argpartition(values, values.size - take)[values.size - take :]
        allv = np.concatenate([self.values, values[idx]])
        allp = np.vstack([self.points, points[idx]])
        keep = np.argsort(allv)[::-1][: self.k]
        self.values, self.points = allv[keep], allp[keep]


class Peak:
    """The largest value seen so far among the kept samples, with a record of where (on a tie the first wins)."""

    def __init__(self) -> None:
        self.value = -math.inf
        self.record: Any = None

    def update(self, values: np.ndarray, keep: np.ndarray | None, record: Callable[[int], Any]) -> None:
        """Take a chunk into account; ``record(i)`` describes sample ``i`` when it is the new largest."""
        if keep is not None and not np.any(keep):
            return
        i = int(np.argmax(values if keep is None else np.where(keep, values, -np.inf)))
        if values[i] > self.value:
            self.value, self.record = float(values[i]), record(i)


class Extent:
    """Count, worst value and bounding box in (x, y) of the samples of a set (the violations of a check)."""

    def __init__(self) -> None:
        self.count = 0
        self.lo = np.full(2, np.inf)
        self.hi = np.full(2, -np.inf)
        self.worst = -math.inf
        self.worst_point: list[float] | None = None

    def update(self, mask: np.ndarray, x: np.ndarray, y: np.ndarray, value: np.ndarray | None = None) -> None:
        """Add the samples of a chunk where ``mask`` holds."""
        if not np.any(mask):
            return
        self.count += int(np.count_nonzero(mask))
        self.lo = np.minimum(self.lo, [np.min(x[mask]), np.min(y[mask])])
        self.hi = np.maximum(self.hi, [np.max(x[mask]), np.max(y[mask])])
        if value is not None:
            i = int(np.argmax(np.where(mask, value, -np.inf)))
            if value[i] > self.worst:
                self.worst, self.worst_point = float(value[i]), [float(x[i]), float(y[i])]

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form: the count, the x and y ranges and the worst value with its point."""
        if not self.count:
            return {"samples": 0, "x_range": None, "y_range": None}
        out: dict[str, Any] = {
            "samples": self.count,
            "x_range": [float(self.lo[0]), float(self.hi[0])],
            "y_range": [float(self.lo[1]), float(self.hi[1])],
        }
        if self.worst_point is not None:
            out.update(max_value=self.worst, at={"x": self.worst_point[0], "y": self.worst_point[1]})
        return out


def _count(keep: np.ndarray | None, m: int) -> int:
    return m if keep is None else int(np.count_nonzero(keep))


def _running_max(current: float, values: np.ndarray, keep: np.ndarray | None, empty: float = -np.inf) -> float:
    """``max(current, max of values over keep)``; ``empty`` stands for the samples not kept."""
    if keep is None:
        return max(current, float(np.max(values)))
    if not np.any(keep):
        return current
    return max(current, float(np.max(np.where(keep, values, empty))))


@dataclass
class ManifoldSamples:
    """What the samples of a rate on the manifold χ = χ_d showed.

    Attributes
    ----------
    samples, checked
        Samples seen, and those that counted (outside the guard regions).
    on_level_set
        Checked samples where the size of the rate's terms is 0 (on the curve: V̇₁ = 0 there, not a violation).
    violations
        Checked samples with the rate above its limit.
    extent
        The violations' count, bounding box in (x, y) and worst value, or None where not tracked.
    max_rate
        Largest rate over the checked samples (-inf when none).
    max_rate_far
        Largest rate where ``|e| >= e_min`` (-inf when none or not tracked).
    top_value, top_point
        The largest rate and its sample point (``top`` check), or None.
    peak_value, peak_record
        The largest rate and the record of its sample (``peak`` check), or -inf and None.

    Examples
    --------
    >>> import numpy as np
    >>> from acvf_design.analysis.verify.checks import ManifoldCheck
    >>> check = ManifoldCheck()
    >>> _ = check.update(np.array([-2.0, 0.5]), 0.0)
    >>> result = check.finish()
    >>> result
    ManifoldSamples(1 violations of 2 checked, max rate 0.5)
    >>> result.samples, result.top_value
    (2, None)
    """

    samples: int
    checked: int
    on_level_set: int
    violations: int
    extent: Extent | None
    max_rate: float
    max_rate_far: float
    top_value: float | None
    top_point: np.ndarray | None
    peak_value: float
    peak_record: Any

    def __repr__(self) -> str:
        return f"ManifoldSamples({self.violations} violations of {self.checked} checked, max rate {self.max_rate:.6g})"


class ManifoldCheck:
    """Accumulates a Lyapunov rate sampled on the manifold χ = χ_d (V̇₁, or the normalised e²/2's on curves).

    Each :meth:`update` takes one chunk of samples and returns its violation mask; :meth:`finish`
    gives the :class:`ManifoldSamples` of every chunk taken.

    Parameters
    ----------
    e_min
        Also track the largest rate where ``|e| >= e_min`` (m; explicit paths: the certified region).
    top
        Keep the largest rate with its sample point (``points`` of :meth:`update`).
    dims
        Coordinates per sample point (3 for (x, e, chi)), for ``top``.
    peak
        Keep the largest rate with ``record(i)`` of its sample.
    extent
        Track the violations' extent in (x, y).
    level_set
        Count the samples where the size of the rate's terms is 0.

    Examples
    --------
    >>> import numpy as np
    >>> from acvf_design.analysis.verify.checks import ManifoldCheck
    >>> check = ManifoldCheck(e_min=1.0, top=True, dims=3)
    >>> rate = np.array([-3.0, -1e-3, 0.2])
    >>> points = np.array([[0.0, 5.0, 0.1], [1.0, 0.5, 0.2], [2.0, -0.2, 0.3]])
    >>> check.update(rate, 0.0, points=points, abs_e=np.abs(points[:, 1])).tolist()
    [False, False, True]
    >>> result = check.finish()
    >>> result.violations, result.max_rate, result.max_rate_far, result.top_point.tolist()
    (1, 0.2, -3.0, [2.0, -0.2, 0.3])
    """

    def __init__(
        self,
        e_min: float | None = None,
        top: bool = False,
        dims: int = 3,
        peak: bool = False,
        extent: bool = False,
        level_set: bool = False,
    ) -> None:
        self.e_min = e_min
        self.top = TopK(1, dims) if top else None
        self.peak = Peak() if peak else None
        self.extent = Extent() if extent else None
        self.level_set = level_set
        self.samples = self.checked = self.on_level_set = self.violations = 0
        self.max_rate = self.max_rate_far = -math.inf

    def update(
        self,
        rate: np.ndarray,
        limit: Any,
        *,
        keep: np.ndarray | None = None,
        points: np.ndarray | None = None,
        abs_e: np.ndarray | None = None,
        size: np.ndarray | None = None,
        xy: tuple[np.ndarray, np.ndarray] | None = None,
        record: Callable[[int], Any] | None = None,
    ) -> np.ndarray:
        """Take one chunk (``keep``: the samples that count, None for all); returns the violation mask."""
        self.samples += rate.shape[0]
        self.checked += _count(keep, rate.shape[0])
        if self.level_set and size is not None:
            self.on_level_set += int(np.count_nonzero((size == 0) if keep is None else keep & (size == 0)))
        bad = rate > limit
        if keep is not None:
            bad = keep & bad
        self.violations += int(np.count_nonzero(bad))
        if self.extent is not None and xy is not None:
            self.extent.update(bad, xy[0], xy[1], rate)
        self.max_rate = _running_max(self.max_rate, rate, keep)
        if self.e_min is not None and abs_e is not None:
            far = abs_e >= self.e_min if keep is None else keep & (abs_e >= self.e_min)
            if np.any(far):
                self.max_rate_far = max(self.max_rate_far, float(np.max(rate[far])))
        if self.top is not None and points is not None:
            self.top.update(rate if keep is None else np.where(keep, rate, -np.inf), points)
        if self.peak is not None and record is not None:
            self.peak.update(rate, keep, record)
        return bad

    def finish(self) -> ManifoldSamples:
        """The counts and largest rates of every chunk taken so far."""
        top_value = float(self.top.values[0]) if self.top is not None and self.top.values.size else None
        top_point = self.top.points[0].copy() if self.top is not None and self.top.values.size else None
        peak_value = self.peak.value if self.peak is not None else -math.inf
        peak_record = self.peak.record if self.peak is not None else None
        return ManifoldSamples(
            self.samples, self.checked, self.on_level_set, self.violations, self.extent, self.max_rate, self.max_rate_far,
            top_value, top_point, peak_value, peak_record,
        )  # fmt: skip


@dataclass
class CompositeSamples:
    """What the samples of the composite V̇ showed.

    Attributes
    ----------
    samples, checked
        Samples seen, and those that counted (outside the guard regions).
    violations
        Checked samples with V̇ above its limit.
    top_values, top_points
        The ``worst`` largest V̇, largest first, with their sample points (empty when not kept).
    peak_value, peak_record
        The largest V̇ with the record of its sample (``peak`` check), or -inf and None.

    Examples
    --------
    >>> import numpy as np
    >>> from acvf_design.analysis.verify.checks import CompositeCheck
    >>> check = CompositeCheck()
    >>> _ = check.update(np.array([-1.0, 2.0, 3.0]), 0.0, keep=np.array([True, True, False]))
    >>> check.finish()
    CompositeSamples(1 violations of 2 checked)
    """

    samples: int
    checked: int
    violations: int
    top_values: np.ndarray
    top_points: np.ndarray
    peak_value: float
    peak_record: Any

    def __repr__(self) -> str:
        return f"CompositeSamples({self.violations} violations of {self.checked} checked)"


class CompositeCheck:
    """Accumulates the composite V̇ = V̇₁ + μV̇₂ over the sampled box (Theorem 1).

    Each :meth:`update` takes one chunk of samples and returns its violation mask; :meth:`finish`
    gives the :class:`CompositeSamples` of every chunk taken.

    Parameters
    ----------
    worst
        Keep the ``worst`` largest V̇ with their sample points.
    dims
        Coordinates per sample point (3 for (x, e, chi) or (x, y, chi)).
    peak
        Keep the largest V̇ with ``record(i)`` of its sample.

    Examples
    --------
    >>> import numpy as np
    >>> from acvf_design.analysis.verify.checks import CompositeCheck
    >>> check = CompositeCheck(worst=2, dims=3, peak=True)
    >>> vdot = np.array([-1.0, 4.0, 2.0])
    >>> points = np.arange(9.0).reshape(3, 3)
    >>> check.update(vdot, 0.0, points=points, record=lambda i: {"sample": i}).tolist()
    [False, True, True]
    >>> result = check.finish()
    >>> result.violations, result.top_values.tolist(), result.peak_record
    (2, [4.0, 2.0], {'sample': 1})
    """

    def __init__(self, worst: int = 0, dims: int = 3, peak: bool = False) -> None:
        self.top = TopK(worst, dims)
        self.peak = Peak() if peak else None
        self.samples = self.checked = self.violations = 0

    def update(
        self,
        vdot: np.ndarray,
        limit: Any,
        *,
        keep: np.ndarray | None = None,
        points: np.ndarray | None = None,
        record: Callable[[int], Any] | None = None,
    ) -> np.ndarray:
        """Take one chunk (``keep``: the samples that count, None for all); returns the violation mask."""
        self.samples += vdot.shape[0]
        self.checked += _count(keep, vdot.shape[0])
        if points is not None:
            self.top.update(vdot if keep is None else np.where(keep, vdot, -np.inf), points)
        bad = vdot > limit
        if keep is not None:
            bad = keep & bad
        self.violations += int(np.count_nonzero(bad))
        if self.peak is not None and record is not None:
            self.peak.update(vdot, keep, record)
        return bad

    def finish(self) -> CompositeSamples:
        """The counts and the largest V̇ of every chunk taken so far."""
        peak_value = self.peak.value if self.peak is not None else -math.inf
        peak_record = self.peak.record if self.peak is not None else None
        return CompositeSamples(self.samples, self.checked, self.violations, self.top.values, self.top.points, peak_value, peak_record)


@dataclass
class ReachingSamples:
    """What the samples of the reaching condition showed.

    Attributes
    ----------
    max_abs_v2dot_residual
        Largest ``|V̇₂ + η χ̃ switch(χ̃/ε)|`` (rad²/s): 0 when V̇₂ is exactly the law's.
    max_abs_rate_residual
        Largest ``|dχ̃/dt + η switch(χ̃/ε)|`` (rad/s).
    literal_violations
        Samples where the literal (18), ``V̇₂ <= -η|χ̃|``, fails beyond rounding.
    max_outside_layer
        Largest ``V̇₂ + η|χ̃|`` where ``|χ̃| >= ε`` (-inf when no sample is outside the layer).

    Examples
    --------
    >>> from acvf_design.analysis.verify.checks import ReachingSamples
    >>> ReachingSamples(0.0, 0.0, 2, 0.0)
    ReachingSamples(residual 0, 2 literal (18) violations)
    """

    max_abs_v2dot_residual: float
    max_abs_rate_residual: float
    literal_violations: int
    max_outside_layer: float

    def __repr__(self) -> str:
        return f"ReachingSamples(residual {self.max_abs_v2dot_residual:.3g}, {self.literal_violations} literal (18) violations)"


class ReachingCheck:
    """Accumulates the reaching condition: dχ̃/dt against −η·switch(χ̃/ε), and V̇₂ against (18).

    Each :meth:`update` takes one chunk of samples; :meth:`finish` gives the :class:`ReachingSamples`
    of every chunk taken.

    Parameters
    ----------
    law
        The sliding-mode law (its ``switching``: ``sat`` or ``sign``).
    gain
        The switching gain η (rad/s).
    eps
        The boundary layer ε (rad) of the sat law; None under the sign law.

    Examples
    --------
    >>> import numpy as np
    >>> from acvf_design.analysis.verify.checks import ReachingCheck
    >>> from acvf_design.laws import get_law
    >>> check = ReachingCheck(get_law("proposed"), gain=1.0, eps=1.0)
    >>> chi_tilde = np.array([-2.0, 0.5, 2.0])
    >>> rate = -np.clip(chi_tilde, -1.0, 1.0)  # exactly -eta sat(chi~/eps)
    >>> check.update(chi_tilde, rate, chi_tilde * rate)
    >>> result = check.finish()
    >>> result.max_abs_rate_residual, result.literal_violations  # (18) fails inside the layer under sat
    (0.0, 1)
    """

    def __init__(self, law: SlidingModeLaw, gain: float, eps: float | None) -> None:
        self.law, self.gain, self.eps = law, gain, eps
        self.v2dot_residual = self.rate_residual = 0.0
        self.literal_violations = 0
        self.outside = -math.inf

    def update(self, chi_tilde: np.ndarray, chi_tilde_dot: np.ndarray, v2dot: np.ndarray, keep: np.ndarray | None = None) -> None:
        """Take one chunk (``keep``: the samples that count, None for all)."""
        if keep is not None and not np.any(keep):
            return
        gain = self.gain
        switched = switch(self.law, chi_tilde / self.eps if self.law.switching == "sat" else chi_tilde)
        bound = -gain * chi_tilde * switched
        self.v2dot_residual = _running_max(self.v2dot_residual, np.abs(v2dot - bound), keep, 0.0)
        self.rate_residual = _running_max(self.rate_residual, np.abs(chi_tilde_dot + gain * switched), keep, 0.0)
        literal = -gain * np.abs(chi_tilde)
        fails = v2dot > literal + threshold(np.abs(literal) + np.abs(v2dot))
        self.literal_violations += int(np.count_nonzero(fails if keep is None else keep & fails))
        outside = np.abs(chi_tilde) >= (self.eps if self.eps is not None else 0.0)
        if keep is not None:
            outside = keep & outside
        if np.any(outside):
            self.outside = max(self.outside, float(np.max(v2dot[outside] - literal[outside])))

    def finish(self) -> ReachingSamples:
        """The largest residuals and the literal (18) violations of every chunk taken so far."""
        return ReachingSamples(self.v2dot_residual, self.rate_residual, self.literal_violations, self.outside)


__all__ = [
    "CompositeCheck",
    "CompositeSamples",
    "ManifoldCheck",
    "ManifoldSamples",
    "ReachingCheck",
    "ReachingSamples",
    "TopK",
]
