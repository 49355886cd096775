"""What counts as a violation and what a check established: the tolerance, the violation limits of each claim, the statuses.

A sampled rate counts as a violation where it exceeds :data:`TOLERANCE` times the size of its terms
(:func:`threshold`): far above rounding, and scale-free, so violations near the origin still count.
The size of the terms is each claim's own:

- composite V̇ (Theorem 1): ``position + μ|χ̃|(η + |dχ̃/dt|)`` (:func:`composite_size`), where the
  position term is ``|e|(v_g + |ė|)`` on explicit paths (``e ė`` bounded factor by factor) and ``|V̇₁|``
  on curves (V₁ is ``φ²/2`` or ``e²/2`` there, whose rate has no such factors);
- V̇₁ on the manifold χ = χ_d: ``|φ| |∇φ| v_g`` (``φ²/2``) or ``|e| v_g`` (``e²/2``) on curves, and no
  tolerance at all on explicit paths (a violation is ``V̇₁ > 0``: every positive sample counts, the strictest reading);
- the literal reaching condition (18): ``V̇₂ > -η|χ̃| + TOLERANCE (η|χ̃| + |V̇₂|)``.

The charts' position terms and manifold tolerances differ in form, not in what they claim: a violation is a
positive rate beyond rounding.
"""

from __future__ import annotations

from collections.abc import Mapping
from enum import Enum
from typing import Any

import numpy as np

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


__all__ = [
    "STATUSES",
    "STATUS_CERTIFIED",
    "STATUS_COUNTEREXAMPLE",
    "STATUS_NOT_ATTEMPTED",
    "STATUS_NO_VIOLATION",
    "STATUS_UNDECIDED",
    "Status",
    "TOLERANCE",
    "composite_size",
    "curve_composite_limit",
    "path_composite_limit",
    "sampled_status",
    "threshold",
    "violates",
    "violation_mask",
]
