""":func:`verify`, the entry point: text is parsed once, the law derived once, and the spec handed to the explicit-path or curve checks."""

from __future__ import annotations

from collections.abc import Mapping

from acvf_design.analysis.boxes import Box, CurveBox
from acvf_design.analysis.verify.claims import VerificationResult
from acvf_design.analysis.verify.explicit import run_explicit
from acvf_design.analysis.verify.options import VerifyOptions, require_verified_law
from acvf_design.analysis.verify.planar import run_curve
from acvf_design.errors import ParameterError
from acvf_design.laws import Law
from acvf_design.laws.derive import Derivation, derive
from acvf_design.paths import PathSpec, parse_path
from acvf_design.sim.model import Model


def verify(
    path: PathSpec | str | Derivation,
    law: Law | str = "proposed",
    params: Mapping[str, float] | None = None,
    model: Model | None = None,
    box: Box | CurveBox | None = None,
    *,
    options: VerifyOptions | None = None,
    progress: bool = False,
) -> VerificationResult:
    """Verify Proposition 1, the reaching condition (18) and Theorem 1 of a sliding-mode law on a path.

    On an explicit path y = f(x) the box is over (x, e, chi) (e = f(x) − y): V̇ of the composite
    V = e²/2 + μχ̃²/2 is sampled and its worst samples refined to a counterexample checked in interval
    arithmetic, Proposition 1 is proven symbolically (else certified with interval branch-and-bound), the
    reaching condition is proven along the closed-loop vector field, the cascade argument is checked and
    Monte Carlo starts are flown. On an implicit or parametric curve the box is a
    :class:`~acvf_design.analysis.boxes.CurveBox` over (x, y, chi): V₁ = φ²/2 or e²/2, the composite V̇
    and the reaching condition are sampled, the guard regions excluded and named.

    Parameters
    ----------
    path
        A :class:`~acvf_design.paths.PathSpec` or a :class:`~acvf_design.laws.derive.Derivation`; path
        text is accepted as a convenience and parsed once (:func:`~acvf_design.paths.parse_path`).
    law
        A sliding-mode law (``"proposed"`` or ``"proposed-sign"``); unused when ``path`` is a derivation.
    params
        Law parameters and ``mu`` (μ of eq. (21)); defaults are the paper's (k 0.12, η 1, ε 1, μ 1).
    model
        Airspeed and wind (default 10 m/s, 5 m/s toward 30°); a turn limit (``a_max``, ``bank_limit``)
        is flown as the simulator flies it. With a roll lag (``model.lagged``) the proofs and samples of
        (x, e, chi) are the model's without the lag (they are about τ = 0) and the result's ``lag`` section
        says which claims hold for the lagged model (sampled over (x, e, chi, phi), and flown).
    box
        The sampled region: a :class:`~acvf_design.analysis.boxes.Box` over (x, e, chi) on explicit paths
        (default x ∈ [−150, 150] m, e ∈ [−40, 40] m, every course), a
        :class:`~acvf_design.analysis.boxes.CurveBox` over (x, y, chi) on curves (default the curve's
        bounding box grown by max(20 m, 25 %), every course).
    options
        Samples, design, seed, refinement, certificate, Monte Carlo runs ... (:class:`VerifyOptions`;
        default ``VerifyOptions()``). A setting the path's chart does not use, changed from its default,
        is refused.
    progress
        Show progress bars on stderr (when it is a terminal).

    Returns
    -------
    VerificationResult
        One typed result per claim (``composite``, ``manifold``, ``reaching`` and, on explicit paths,
        ``cascade`` and ``montecarlo``; ``lag`` with a roll lag), the verdict, and ``to_dict()`` for JSON.

    Raises
    ------
    ParameterError
        For μ <= 0 or another bad gain, a zero-width box, more samples than ``options.max_samples``, a law
        other than the proposed ones, a roll lag with ``a_max``, a box of the wrong kind, or a setting the
        path's chart does not use.
    PathDomainError
        Where the path or the closed loop is undefined in the box.

    Examples
    --------
    >>> from acvf_design.analysis.verify import VerifyOptions, verify
    >>> r = verify("implicit: x**2 + y**2 - 2500", options=VerifyOptions(samples=256))
    >>> r.manifold.status, r.manifold.violations, r.reaching.status
    ('no_violation_sampled', 0, 'no_violation_sampled')
    >>> verify("implicit: x**2 + y**2 - 2500", options=VerifyOptions(refine=False))
    Traceback (most recent call last):
    ...
    acvf_design.errors.ParameterError: on an implicit or parametric curve refine does not apply (explicit paths y = f(x) only): leave it at its default
    """
    options = options if options is not None else VerifyOptions()
    require_verified_law(path.law if isinstance(path, Derivation) else law)
    if model is not None and model.heading_form:
        raise ParameterError(
            f"verify works on the course form (2)-(3), which is undefined for a wind at or above the airspeed ({model.wind_speed:g} m/s "
            f">= {model.airspeed:g} m/s): fly such winds with simulate"
        )
    if isinstance(path, Derivation):
        derivation = path
    else:
        derivation = derive(parse_path(path) if isinstance(path, str) else path, law)
    if derivation.spec.is_curve:
        if box is not None and not isinstance(box, CurveBox):
            raise ParameterError("on an implicit or parametric curve the box is over (x, y, chi): pass a CurveBox")
        return run_curve(derivation, params, model, box, options, progress)
    if isinstance(box, CurveBox):
        raise ParameterError("on an explicit path the box is over (x, e, chi): pass a Box")
    return run_explicit(derivation, params, model, box, options, progress)


__all__ = ["verify"]
