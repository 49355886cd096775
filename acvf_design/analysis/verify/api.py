""":func:`verify`, the entry point: text is parsed once, the law derived once, and the spec handed to the explicit-path or curve verification."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from acvf_design.analysis.boxes import Box, CurveBox
from acvf_design.analysis.verify.common import MAX_SAMPLES, require_verified_law
from acvf_design.analysis.verify.curve_result import CurveVerificationResult
from acvf_design.analysis.verify.curves import verify_curve
from acvf_design.analysis.verify.evaluate import require_static_model
from acvf_design.analysis.verify.explicit import DEFAULT_CHUNK, DEFAULT_SAMPLES, verify_path
from acvf_design.analysis.verify.result import VerificationResult
from acvf_design.analysis.verify.symbolic import DEFAULT_E_MIN
from acvf_design.analysis.verify.theorem1 import RUN_DURATION_S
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
    box: Box | CurveBox | Any | None = None,
    *,
    samples: int = DEFAULT_SAMPLES,
    design: str = "sobol",
    seed: int = 0,
    chunk: int = DEFAULT_CHUNK,
    worst: int = 5,
    refine: bool = True,
    certify: bool = True,
    e_min: float = DEFAULT_E_MIN,
    max_boxes: int = 20000,
    montecarlo_cases: int = 0,
    montecarlo_duration: float = 30.0,
    montecarlo_dt: float = 1e-3,
    progress: bool = False,
    backend: str = "auto",
    max_samples: int = MAX_SAMPLES,
    run_duration: float = RUN_DURATION_S,
) -> VerificationResult | CurveVerificationResult:
    """Verify Proposition 1, the reaching condition (18) and Theorem 1 of a sliding-mode law on a path.

    On an implicit or parametric curve this is :func:`~acvf_design.analysis.verify.verify_curve` (V₁ = φ²/2
    or e²/2 sampled over an (x, y, χ) :class:`~acvf_design.analysis.boxes.CurveBox`, the guard regions
    excluded and named), which returns a :class:`~acvf_design.analysis.verify.CurveVerificationResult`;
    ``design``, ``chunk``, ``worst``, ``refine``, ``certify``, ``e_min``, ``max_boxes``, the Monte Carlo
    options and ``backend`` apply to explicit paths only.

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
        Airspeed and wind (default 10 m/s, 5 m/s toward 30°).
    box
        The sampled region over (x, e, chi) (default x ∈ [−150, 150] m, e ∈ [−40, 40] m, every course).
    samples
        Number of samples (Sobol) or approximate number (grid: the nearest cube).
    design
        ``"sobol"`` (scrambled, seeded) or ``"grid"``.
    worst
        Number of worst samples kept (the largest V̇, and the violations of smallest V); the first
        :data:`~acvf_design.analysis.verify.refine.MAX_REFINED` of each are refined.
    refine
        Refine the worst samples with IPOPT.
    certify
        Attempt the interval certificate of Proposition 1 on ``|e| >= e_min``.
    montecarlo_cases
        Number of closed-loop runs from random starts in the box (0: none).
    backend
        Sampling on the compiled array kernels (``"compiled"``), on the generated NumPy code
        (``"numpy"``), or ``"auto"``: compiled for large runs where a C compiler exists.
    max_samples
        Refuse more samples than this (:data:`~acvf_design.analysis.verify.common.MAX_SAMPLES`, about
        a minute of sampling per 1e8 samples); raise it to run more.
    run_duration
        Horizon (s) of the closed-loop run flown from a counterexample state (0: none).

    Raises
    ------
    ParameterError
        For μ <= 0 or another bad gain, a zero-width box, no samples or more than ``max_samples``, a law
        other than the proposed ones, or a model with a roll lag (``roll_tau > 0``).
    PathDomainError
        Where the path or the closed loop is undefined in the box.
    """
    require_verified_law(path.law if isinstance(path, Derivation) else law)
    require_static_model(model or Model())
    if isinstance(path, Derivation):
        derivation = path
    else:
        derivation = derive(parse_path(path) if isinstance(path, str) else path, law)
    if derivation.spec.is_curve:
        # implicit and parametric curves: V1 = phi^2/2 or e^2/2 over an (x, y, chi) box
        if box is not None and not isinstance(box, CurveBox):
            raise ParameterError("on an implicit or parametric curve the box is over (x, y, chi): pass a CurveBox")
        return verify_curve(derivation, law, params, model, box, samples=samples, seed=seed, progress=progress, max_samples=max_samples)
    return verify_path(
        derivation,
        params,
        model,
        box,
        samples=samples,
        design=design,
        seed=seed,
        chunk=chunk,
        worst=worst,
        refine=refine,
        certify=certify,
        e_min=e_min,
        max_boxes=max_boxes,
        montecarlo_cases=montecarlo_cases,
        montecarlo_duration=montecarlo_duration,
        montecarlo_dt=montecarlo_dt,
        progress=progress,
        backend=backend,
        max_samples=max_samples,
        run_duration=run_duration,
    )


__all__ = ["verify"]
