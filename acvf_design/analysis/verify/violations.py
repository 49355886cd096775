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

    A ``str`` enum: each member compares equal to its value, the form the JSON results carry
    (:data:`STATUSES`).

    Parameters
    ----------
    value
        One of the status strings above (``Status("certified")`` is :attr:`CERTIFIED`).
    names, module, qualname, type, start, boundary
        The arguments of :class:`enum.Enum`'s functional API (which creates a new enum); a status is
        looked up by ``value`` alone.

    Examples
    --------
    >>> from acvf_design.analysis.verify import Status
    >>> Status("certified") is Status.CERTIFIED, Status.CERTIFIED == "certified"
    (True, True)
    >>> [s.value for s in Status][:3]
    ['certified', 'counterexample', 'no_violation_sampled']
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
    """The status of a sampled check: ``counterexample`` with a violation, else ``no_violation_sampled`` (empirical).

    Parameters
    ----------
    violations
        Number of samples that violated the check.

    Returns
    -------
    str
        :data:`STATUS_COUNTEREXAMPLE` when ``violations`` is nonzero, else :data:`STATUS_NO_VIOLATION`.

    Examples
    --------
    >>> from acvf_design.analysis.verify.violations import sampled_status
    >>> sampled_status(0), sampled_status(3)
    ('no_violation_sampled', 'counterexample')
    """
    return STATUS_COUNTEREXAMPLE if violations else STATUS_NO_VIOLATION


def threshold(*sizes: Any) -> Any:
    """``TOLERANCE`` times the product of ``sizes``, multiplied left to right: a rate above it is a violation.

    Parameters
    ----------
    *sizes
        Sizes of the rate's terms (floats or NumPy arrays, which broadcast); none gives :data:`TOLERANCE`.

    Returns
    -------
    float or numpy.ndarray
        The violation limit, in the units of the rate.

    Examples
    --------
    >>> import numpy as np
    >>> from acvf_design.analysis.verify.violations import threshold
    >>> threshold(), threshold(2.0, 3.0)
    (1e-10, 6e-10)
    >>> threshold(np.array([0.0, 1e10])).tolist()
    [0.0, 1.0]
    """
    limit: Any = TOLERANCE
    for size in sizes:
        limit = limit * size
    return limit


def composite_size(position: Any, chi_tilde: Any, chi_tilde_dot: Any, mu: float, gain: float) -> Any:
    """Size of the terms of the composite V̇: ``position + μ|χ̃|(η + |dχ̃/dt|)`` (``position``: see the module docstring)."""
    return position + mu * np.abs(chi_tilde) * (gain + np.abs(chi_tilde_dot))


def path_composite_limit(out: Mapping[str, Any], mu: float, gain: float) -> Any:
    """The violation limit of the composite V̇ on an explicit path, from the evaluated samples ``out``.

    ``TOLERANCE * (|e|(v_g + |ė|) + μ|χ̃|(η + |dχ̃/dt|))``.

    Parameters
    ----------
    out
        Evaluated samples with ``e`` (m), ``v_g``, ``e_dot`` (m/s), ``chi_tilde`` (rad) and ``chi_tilde_dot``
        (rad/s), e.g. from :class:`~acvf_design.analysis.verify.evaluate.PathEvaluator`.
    mu
        The weight μ of V = e²/2 + μχ̃²/2.
    gain
        The law's switching gain η (rad/s).

    Returns
    -------
    float or numpy.ndarray
        The limit (m²/s) above which a sample's V̇ is a violation, one per sample.

    Examples
    --------
    >>> from acvf_design.analysis.verify.violations import path_composite_limit
    >>> out = {"e": 2.0, "v_g": 10.0, "e_dot": -3.0, "chi_tilde": 0.5, "chi_tilde_dot": -1.0}
    >>> float(path_composite_limit(out, mu=1.0, gain=1.0))  # 1e-10 * (2 * 13 + 0.5 * 2)
    2.7e-09
    """
    position = np.abs(out["e"]) * (out["v_g"] + np.abs(out["e_dot"]))
    return threshold(composite_size(position, out["chi_tilde"], out["chi_tilde_dot"], mu, gain))


def violation_mask(out: Mapping[str, Any], mu: float, gain: float) -> np.ndarray:
    """Where V̇ > 0 beyond rounding on an explicit path: ``vdot > TOLERANCE * (|e|(v_g + |ė|) + μ|χ̃|(η + |dχ̃/dt|))``.

    Parameters
    ----------
    out
        Evaluated samples: ``vdot`` (m²/s) and the terms of :func:`path_composite_limit`.
    mu
        The weight μ of V = e²/2 + μχ̃²/2.
    gain
        The law's switching gain η (rad/s).

    Returns
    -------
    numpy.ndarray
        Boolean, True where the sample's V̇ exceeds :func:`path_composite_limit`.

    Examples
    --------
    >>> import numpy as np
    >>> from acvf_design.analysis.verify.violations import violation_mask
    >>> out = {"vdot": np.array([1.0, 1e-12, -1.0]), "e": np.full(3, 2.0), "v_g": np.full(3, 10.0),
    ...        "e_dot": np.zeros(3), "chi_tilde": np.zeros(3), "chi_tilde_dot": np.zeros(3)}
    >>> violation_mask(out, mu=1.0, gain=1.0).tolist()
    [True, False, False]
    """
    return np.asarray(out["vdot"]) > path_composite_limit(out, mu, gain)


def violates(point: Mapping[str, float], mu: float, gain: float) -> bool:
    """:func:`violation_mask` at one evaluated point.

    Parameters
    ----------
    point
        One evaluated point of an explicit path (floats: ``vdot`` and the terms of :func:`path_composite_limit`),
        e.g. :meth:`~acvf_design.analysis.verify.evaluate.PathEvaluator.point`.
    mu
        The weight μ of V = e²/2 + μχ̃²/2.
    gain
        The law's switching gain η (rad/s).

    Returns
    -------
    bool
        True where V̇ > 0 beyond rounding there.

    Examples
    --------
    >>> from acvf_design.analysis.verify.violations import violates
    >>> point = {"vdot": 0.5, "e": 2.0, "v_g": 10.0, "e_dot": 1.0, "chi_tilde": 0.1, "chi_tilde_dot": -0.1}
    >>> violates(point, mu=1.0, gain=1.0), violates({**point, "vdot": -0.5}, mu=1.0, gain=1.0)
    (True, False)
    """
    return bool(violation_mask({k: np.asarray([v]) for k, v in point.items()}, mu, gain)[0])


def curve_composite_limit(v1dot: Any, chi_tilde: Any, chi_tilde_dot: Any, mu: float, gain: float) -> Any:
    """The violation limit of the composite V̇ on a curve: ``TOLERANCE * (|V̇₁| + μ|χ̃|(η + |dχ̃/dt|))``.

    Parameters
    ----------
    v1dot
        The rate of V₁ (φ²/2 or e²/2) at the samples.
    chi_tilde, chi_tilde_dot
        The course error χ̃ (rad) and its rate (rad/s) at the samples.
    mu
        The weight μ of V = V₁ + μχ̃²/2.
    gain
        The law's switching gain η (rad/s).

    Returns
    -------
    float or numpy.ndarray
        The limit above which a sample's V̇ is a violation, one per sample.

    Examples
    --------
    >>> from acvf_design.analysis.verify.violations import curve_composite_limit
    >>> float(curve_composite_limit(-4.0, 0.5, -1.0, mu=2.0, gain=1.0))  # 1e-10 * (4 + 2 * 0.5 * 2)
    6e-10
    """
    return threshold(composite_size(np.abs(v1dot), chi_tilde, chi_tilde_dot, mu, gain))


__all__ = [
    "STATUSES",
    "STATUS_CERTIFIED",
    "STATUS_COUNTEREXAMPLE",
    "STATUS_NOT_ATTEMPTED",
    "STATUS_NO_VIOLATION",
    "STATUS_UNDECIDED",
    "TOLERANCE",
    "Status",
    "curve_composite_limit",
    "path_composite_limit",
    "sampled_status",
    "threshold",
    "violates",
    "violation_mask",
]
