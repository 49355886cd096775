"""What every verification check shares: the violation tolerance, the statuses, running trackers and provenance.

A sampled rate counts as a violation where it exceeds :data:`TOLERANCE` times the size of its terms
(:func:`threshold`): far above rounding, and scale-free, so violations near the origin still count.
The size of the terms is each claim's own:

- composite V̇ (Theorem 1): ``position + μ|χ̃|(η + |dχ̃/dt|)`` (:func:`composite_size`), where the
  position term is ``|e|(v_g + |ė|)`` on explicit paths (``e ė`` bounded factor by factor) and ``|V̇₁|``
  on curves (V₁ is ``φ²/2`` or ``e²/2`` there, whose rate has no such factors);
- V̇₁ on the manifold χ = χ_d: ``|φ| |∇φ| v_g`` (``φ²/2``) or ``|e| v_g`` (``e²/2``) on curves, and no
  tolerance at all on explicit paths (a violation is ``V̇₁ > 0``, the count the explicit check has
  always reported);
- the literal reaching condition (18): ``V̇₂ > -η|χ̃| + TOLERANCE (η|χ̃| + |V̇₂|)``.

The two position terms and the two manifold tolerances are kept as they were so that no reported
number moves; they agree in what they claim (a violation is a positive rate beyond rounding).
"""

from __future__ import annotations

import math
import platform
import sys
from collections.abc import Callable, Mapping
from enum import Enum
from importlib import metadata
from typing import Any

import numpy as np

from acvf_design.errors import ParameterError
from acvf_design.version import __version__

#: A rate counts as a violation where it exceeds this fraction of the size of its terms.
TOLERANCE = 1e-10


class Status(str, Enum):
    """What a check established; the counts (samples, violations, boxes) are fields beside it, never inside it.

    - ``certified`` — proven (symbolically or with interval arithmetic; the check's ``proof`` names
      which and its ``scope`` what it covers);
    - ``counterexample`` — a violation was found (``proven_by_interval_arithmetic`` says whether its sign is proven);
    - ``no_violation_sampled`` — no violation among the check's samples (empirical, not a proof);
    - ``undecided`` — a proof was attempted and its budget ran out;
    - ``not_attempted`` — the check did not run (its ``reason`` says why).
    """

    CERTIFIED = "certified"
    COUNTEREXAMPLE = "counterexample"
    NO_VIOLATION_SAMPLED = "no_violation_sampled"
    UNDECIDED = "undecided"
    NOT_ATTEMPTED = "not_attempted"


STATUS_CERTIFIED = Status.CERTIFIED.value
STATUS_COUNTEREXAMPLE = Status.COUNTEREXAMPLE.value
STATUS_NO_VIOLATION = Status.NO_VIOLATION_SAMPLED.value
STATUS_UNDECIDED = Status.UNDECIDED.value
STATUS_NOT_ATTEMPTED = Status.NOT_ATTEMPTED.value
#: Every status value, for checking.
STATUSES = tuple(s.value for s in Status)


#: The laws whose Lyapunov analysis (the paper's arccosine field, V₁ and V = V₁ + μχ̃²/2) verify checks.
VERIFIED_LAWS = ("proposed", "proposed-sign")
#: The most samples a verification takes unless the caller raises the limit (about a minute of sampling per 1e8).
MAX_SAMPLES = 2**28
#: The most RK4 steps (cases × duration / dt) of a Monte Carlo check unless the caller raises the limit.
MAX_MC_STEPS = 2 * 10**8


def require_verified_law(law: Any) -> None:
    """Refuse a law whose Lyapunov analysis is not the paper's (the baselines have their own fields and no V to check)."""
    name = getattr(law, "name", law)
    if name not in VERIFIED_LAWS:
        raise ParameterError(
            f"verify checks the paper's Lyapunov analysis, which is that of the laws {', '.join(VERIFIED_LAWS)}; {name!r} is not one of them"
        )


def require_budget(what: str, amount: float, limit: float, remedy: str) -> None:
    """Refuse work above ``limit`` (``amount`` of ``what``), saying how to run it anyway (``remedy``)."""
    if amount > limit:
        raise ParameterError(f"{what}: {amount:.3g} exceeds the limit {limit:.3g}; {remedy}")


def sampled_status(violations: int) -> str:
    """The status of a sampled check: ``counterexample`` with a violation, else ``no_violation_sampled`` (empirical)."""
    return STATUS_COUNTEREXAMPLE if violations else STATUS_NO_VIOLATION


def threshold(*sizes: Any) -> Any:
    """``TOLERANCE`` times the product of ``sizes``, multiplied left to right: a rate above it is a violation."""
    limit: Any = TOLERANCE
    for size in sizes:
        limit = limit * size
    return limit


def composite_size(position: Any, chi_tilde: Any, chi_tilde_dot: Any, mu: float, gain: float) -> Any:
    """Size of the terms of the composite V̇: ``position + μ|χ̃|(η + |dχ̃/dt|)`` (``position``: see the module docstring)."""
    return position + mu * np.abs(chi_tilde) * (gain + np.abs(chi_tilde_dot))


def path_composite_limit(out: Mapping[str, Any], mu: float, gain: float) -> Any:
    """The violation limit of the composite V̇ on an explicit path, from the evaluated samples ``out``."""
    position = np.abs(out["e"]) * (out["v_g"] + np.abs(out["e_dot"]))
    return threshold(composite_size(position, out["chi_tilde"], out["chi_tilde_dot"], mu, gain))


def violation_mask(out: Mapping[str, Any], mu: float, gain: float) -> np.ndarray:
    """Where V̇ > 0 beyond rounding on an explicit path: ``vdot > TOLERANCE * (|e|(v_g + |ė|) + μ|χ̃|(η + |dχ̃/dt|))``."""
    return np.asarray(out["vdot"]) > path_composite_limit(out, mu, gain)


def violates(point: Mapping[str, float], mu: float, gain: float) -> bool:
    """:func:`violation_mask` at one evaluated point."""
    return bool(violation_mask({k: np.asarray([v]) for k, v in point.items()}, mu, gain)[0])


def curve_composite_limit(v1dot: Any, chi_tilde: Any, chi_tilde_dot: Any, mu: float, gain: float) -> Any:
    """The violation limit of the composite V̇ on a curve: ``TOLERANCE * (|V̇₁| + μ|χ̃|(η + |dχ̃/dt|))``."""
    return threshold(composite_size(np.abs(v1dot), chi_tilde, chi_tilde_dot, mu, gain))


def versions() -> dict[str, str]:
    """Versions of the toolkit and of the libraries a verification result depends on (its provenance)."""
    out = {"acvf_design": __version__, "python": platform.python_version()}
    for name in ("numpy", "scipy", "sympy", "casadi", "mpmath", "python-flint"):
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = "not installed"
    return out


def whole(name: str, value: Any) -> int:
    """``value`` as a positive whole number, or a :class:`ParameterError` naming ``name``."""
    if int(value) != value or value < 1:
        raise ParameterError(f"{name} must be a positive whole number, got {value!r}")
    return int(value)


class TopK:
    """The ``k`` largest values seen so far, with their points (on a tie the later chunk wins)."""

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


def progress_bar(total: int, enabled: bool, desc: str = "verify", unit: str = "samples") -> Any:
    """A tqdm bar on stderr, shown only when ``enabled`` and stderr is a terminal."""
    from tqdm import tqdm

    return tqdm(
        total=total, unit=unit, unit_scale=unit == "samples", disable=not (enabled and sys.stderr.isatty()), file=sys.stderr, desc=desc
    )


__all__ = [
    "MAX_MC_STEPS",
    "MAX_SAMPLES",
    "STATUSES",
    "STATUS_CERTIFIED",
    "STATUS_COUNTEREXAMPLE",
    "STATUS_NOT_ATTEMPTED",
    "STATUS_NO_VIOLATION",
    "STATUS_UNDECIDED",
    "Status",
    "TOLERANCE",
    "Extent",
    "Peak",
    "TopK",
    "composite_size",
    "curve_composite_limit",
    "path_composite_limit",
    "progress_bar",
    "VERIFIED_LAWS",
    "require_budget",
    "require_verified_law",
    "sampled_status",
    "threshold",
    "versions",
    "violates",
    "violation_mask",
    "whole",
]
