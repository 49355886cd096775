"""The settings of a verification (:class:`VerifyOptions`), the limits on its work, and the checks of its inputs.

One options object serves both charts: explicit paths y = f(x), sampled over (x, e, chi), and implicit or
parametric curves, sampled over (x, y) and (x, y, chi). Most settings belong to the explicit path's checks
(the grid design, the IPOPT refinement, the interval certificate, the Monte Carlo runs and the run from the
counterexample all work in its (x, e) chart); :meth:`VerifyOptions.check_for` refuses, with a one-line
:class:`~acvf_design.errors.ParameterError`, a setting changed from its default that the path's chart does
not use, so nothing is ignored silently.
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass, fields
from typing import Any

from acvf_design.errors import ParameterError

#: The laws whose Lyapunov analysis (the paper's arccosine field, V₁ and V = V₁ + μχ̃²/2) verify checks.
VERIFIED_LAWS = ("proposed", "proposed-sign")
#: The most samples a verification takes unless the caller raises the limit (about a minute of sampling per 1e8).
MAX_SAMPLES = 2**28
#: The most RK4 steps (cases × duration / dt) of a Monte Carlo check unless the caller raises the limit.
MAX_MC_STEPS = 2 * 10**8
#: Default number of samples (of the box on explicit paths; of each check on curves).
DEFAULT_SAMPLES = 2**16
#: Samples evaluated at once on explicit paths (memory stays flat in the total).
DEFAULT_CHUNK = 2**16
#: Samples evaluated at once on curves.
CURVE_CHUNK = 2**13
#: Default horizon (s) of the run flown from the counterexample state.
RUN_DURATION_S = 30.0
#: Default smallest |e| (m) of the certified manifold region (V̇₁ = 0 at e = 0).
DEFAULT_E_MIN = 0.01

#: Which chart each setting applies to: "both", "explicit" (y = f(x)) or "curve" (implicit and parametric).
APPLIES_TO = {
    "samples": "both",
    "seed": "both",
    "chunk": "both",
    "max_samples": "both",
    "design": "explicit",
    "worst": "explicit",
    "refine": "explicit",
    "certify": "explicit",
    "e_min": "explicit",
    "max_boxes": "explicit",
    "montecarlo_cases": "explicit",
    "montecarlo_duration": "explicit",
    "montecarlo_dt": "explicit",
    "backend": "explicit",
    "run_duration": "explicit",
    "keep_points": "curve",
}


def whole(name: str, value: Any) -> int:
    """``value`` as a positive whole number, or a :class:`ParameterError` naming ``name``."""
    if int(value) != value or value < 1:
        raise ParameterError(f"{name} must be a positive whole number, got {value!r}")
    return int(value)


def require_budget(what: str, amount: float, limit: float, remedy: str) -> None:
    """Refuse work above ``limit`` (``amount`` of ``what``), saying how to run it anyway (``remedy``)."""
    if amount > limit:
        raise ParameterError(f"{what}: {amount:.3g} exceeds the limit {limit:.3g}; {remedy}")


def require_verified_law(law: Any) -> None:
    """Refuse a law whose Lyapunov analysis is not the paper's (the baselines have their own fields and no V to check).

    Parameters
    ----------
    law
        A :class:`~acvf_design.laws.Law` or a law name.

    Raises
    ------
    ParameterError
        Unless the law is one of :data:`VERIFIED_LAWS`.

    Examples
    --------
    >>> from acvf_design.analysis.verify import require_verified_law
    >>> require_verified_law("proposed-sign")
    >>> require_verified_law("nelson")
    Traceback (most recent call last):
    ...
    acvf_design.errors.ParameterError: verify checks the paper's Lyapunov analysis, which is that of the laws proposed, proposed-sign; 'nelson' is not one of them
    """
    name = getattr(law, "name", law)
    if name not in VERIFIED_LAWS:
        raise ParameterError(
            f"verify checks the paper's Lyapunov analysis, which is that of the laws {', '.join(VERIFIED_LAWS)}; {name!r} is not one of them"
        )


def grid_size(n: int) -> int:
    """Points per axis of the grid design of about ``n`` samples (the nearest cube, at least 2 per axis).

    Parameters
    ----------
    n
        The number of samples asked for.

    Returns
    -------
    int
        The rounded cube root of ``n``, at least 2.

    Examples
    --------
    >>> from acvf_design.analysis.verify.options import grid_size
    >>> grid_size(1000), grid_size(1100), grid_size(1)
    (10, 10, 2)
    """
    return max(2, int(round(n ** (1.0 / 3.0))))


@dataclass(frozen=True)
class VerifyOptions:
    """How :func:`~acvf_design.analysis.verify.verify` samples, refines, certifies and flies.

    Settings marked *explicit paths* belong to the (x, e, chi) chart of y = f(x); on an implicit or
    parametric curve a value other than the default is refused (:meth:`check_for`), never ignored.

    Parameters
    ----------
    samples
        Number of samples: of the box (Sobol), or about that many (grid: the nearest cube) on explicit
        paths; of the (x, y) manifold check and, separately, of the (x, y, chi) composite check on curves.
    seed
        Seed of the Sobol scrambling (the composite check of a curve uses ``seed + 1``, the Monte Carlo
        starts ``seed + 1``).
    chunk
        Samples evaluated at once (memory stays flat in the total); None: :data:`DEFAULT_CHUNK` on
        explicit paths, :data:`CURVE_CHUNK` on curves.
    max_samples
        Refuse more samples than this (:data:`MAX_SAMPLES`, about a minute of sampling per 1e8 samples);
        raise it to run more.
    design
        *Explicit paths.* ``"sobol"`` (scrambled, seeded) or ``"grid"``.
    worst
        *Explicit paths.* Number of worst samples kept (the largest V̇, and the violations of smallest V);
        the first :data:`~acvf_design.analysis.verify.counterexample.MAX_REFINED` of each are refined.
    refine
        *Explicit paths.* Refine the worst samples with IPOPT.
    certify
        *Explicit paths.* Attempt the interval certificate of Proposition 1 on ``|e| >= e_min`` where the
        symbolic proof does not reduce.
    e_min
        *Explicit paths.* Smallest |e| (m) of the interval certificate's region (V̇₁ = 0 at e = 0).
    max_boxes
        *Explicit paths.* Budget of the interval certificate (boxes per region of e).
    montecarlo_cases
        *Explicit paths.* Number of closed-loop runs from Sobol starts in the box (0: none).
    montecarlo_duration
        *Explicit paths.* Horizon (s) of the Monte Carlo runs: a case counts as settled by then.
    montecarlo_dt
        *Explicit paths.* RK4 step (s) of the Monte Carlo runs.
    backend
        *Explicit paths.* Sampling on the compiled array kernels (``"compiled"``), on the generated NumPy
        code (``"numpy"``), or ``"auto"``: compiled for large runs where a C compiler exists.
    run_duration
        *Explicit paths.* Horizon (s) of the closed-loop run flown from a counterexample state (0: none).
    keep_points
        *Curves.* Keep up to this many manifold sample points of each kind (violations of V₁, of the
        normalised e²/2, excluded ones) in :attr:`~acvf_design.analysis.verify.VerificationResult.points`,
        for :meth:`~acvf_design.analysis.verify.VerificationResult.plot`.

    Raises
    ------
    ParameterError
        For an unknown design, a sample count, chunk or ``worst`` that is not a positive whole number, a
        non-positive ``e_min``, negative Monte Carlo cases, a non-positive Monte Carlo horizon or step, or
        more Monte Carlo steps than :data:`MAX_MC_STEPS`.

    Examples
    --------
    >>> from acvf_design.analysis.verify import VerifyOptions
    >>> opts = VerifyOptions(samples=1024, refine=False)
    >>> opts.samples, opts.design, opts.chunk_for(curve=False), opts.chunk_for(curve=True)
    (1024, 'sobol', 65536, 8192)
    >>> VerifyOptions(samples=512).check_for(curve=True)  # only settings a curve uses: fine
    >>> VerifyOptions(refine=False).check_for(curve=True)
    Traceback (most recent call last):
    ...
    acvf_design.errors.ParameterError: on an implicit or parametric curve refine does not apply (explicit paths y = f(x) only): leave it at its default
    """

    samples: int = DEFAULT_SAMPLES
    seed: int = 0
    chunk: int | None = None
    max_samples: int = MAX_SAMPLES
    design: str = "sobol"
    worst: int = 5
    refine: bool = True
    certify: bool = True
    e_min: float = DEFAULT_E_MIN
    max_boxes: int = 20000
    montecarlo_cases: int = 0
    montecarlo_duration: float = 30.0
    montecarlo_dt: float = 1e-3
    backend: str = "auto"
    run_duration: float = RUN_DURATION_S
    keep_points: int = 0

    def __post_init__(self) -> None:
        if self.design not in ("sobol", "grid"):
            raise ParameterError(f"design must be 'sobol' or 'grid', got {self.design!r}")
        object.__setattr__(self, "samples", whole("samples", self.samples))
        if self.chunk is not None:
            object.__setattr__(self, "chunk", whole("chunk", self.chunk))
        object.__setattr__(self, "worst", whole("worst", self.worst))
        if not (math.isfinite(self.e_min) and self.e_min > 0):
            raise ParameterError(f"e_min must be positive, got {self.e_min:g} m")
        if self.montecarlo_cases < 0:
            raise ParameterError(f"montecarlo_cases must be 0 or more, got {self.montecarlo_cases}")
        if self.montecarlo_cases:
            duration, dt = self.montecarlo_duration, self.montecarlo_dt
            if not (math.isfinite(duration) and duration > 0 and math.isfinite(dt) and dt > 0):
                raise ParameterError(f"the Monte Carlo horizon and step must be positive, got {duration:g} s and {dt:g} s")
            require_budget(
                "Monte Carlo RK4 steps (cases x duration / dt)",
                self.montecarlo_cases * duration / dt,
                MAX_MC_STEPS,
                "use fewer --mc-cases or a larger --mc-dt",
            )

    def chunk_for(self, curve: bool) -> int:
        """The chunk size on an explicit path (``curve`` False) or a curve: :attr:`chunk`, else the chart's default.

        Parameters
        ----------
        curve
            ``True`` for an implicit or parametric curve, ``False`` for an explicit path y = f(x).

        Returns
        -------
        int
            Samples evaluated at once: :attr:`chunk` when set, else :data:`CURVE_CHUNK` on a curve and
            :data:`DEFAULT_CHUNK` on an explicit path.

        Examples
        --------
        >>> VerifyOptions().chunk_for(curve=False), VerifyOptions().chunk_for(curve=True)
        (65536, 8192)
        >>> VerifyOptions(chunk=4096).chunk_for(curve=True)
        4096
        """
        if self.chunk is not None:
            return self.chunk
        return CURVE_CHUNK if curve else DEFAULT_CHUNK

    def total_samples(self, curve: bool) -> int:
        """The samples the verification evaluates: the design's on explicit paths (a grid's cube), twice :attr:`samples` on curves.

        Parameters
        ----------
        curve
            ``True`` for an implicit or parametric curve (a manifold check and a composite check of
            :attr:`samples` each), ``False`` for an explicit path y = f(x).

        Returns
        -------
        int
            On a curve ``2 * samples``; on an explicit path :attr:`samples` for the Sobol design, or
            ``grid_size(samples) ** 3`` (:func:`grid_size`) for the grid.

        Examples
        --------
        >>> VerifyOptions(samples=1000).total_samples(curve=True)
        2000
        >>> VerifyOptions(samples=1000).total_samples(curve=False)
        1000
        >>> VerifyOptions(samples=1100, design="grid").total_samples(curve=False)  # 10 points per axis
        1000
        """
        if curve:
            return 2 * self.samples
        return self.samples if self.design == "sobol" else grid_size(self.samples) ** 3

    def check_for(self, curve: bool) -> None:
        """Refuse a setting, changed from its default, that the chart does not use (``curve``: implicit or parametric), and too many samples.

        Which chart each setting belongs to is :data:`APPLIES_TO`; the samples counted against
        :attr:`max_samples` are :meth:`total_samples`. Returns ``None`` when nothing is refused.

        Parameters
        ----------
        curve
            ``True`` for an implicit or parametric curve, ``False`` for an explicit path y = f(x).

        Raises
        ------
        ParameterError
            Naming the first such setting, or the sample budget exceeded.

        Examples
        --------
        >>> VerifyOptions(samples=512).check_for(curve=False)
        >>> VerifyOptions(keep_points=10).check_for(curve=False)
        Traceback (most recent call last):
        ...
        acvf_design.errors.ParameterError: on an explicit path keep_points does not apply (implicit and parametric curves only): leave it at its default
        >>> VerifyOptions(samples=2**20, max_samples=2**20).check_for(curve=True)  # 2 * 2**20 samples on a curve
        Traceback (most recent call last):
        ...
        acvf_design.errors.ParameterError: samples: 2.1e+06 exceeds the limit 1.05e+06; raise max_samples (--max-samples) to run it anyway
        """
        chart = "curve" if curve else "explicit"
        for f in fields(self):
            applies = APPLIES_TO[f.name]
            if applies not in ("both", chart) and getattr(self, f.name) != f.default:
                where = "explicit paths y = f(x) only" if applies == "explicit" else "implicit and parametric curves only"
                kind = "an implicit or parametric curve" if curve else "an explicit path"
                raise ParameterError(f"on {kind} {f.name} does not apply ({where}): leave it at its default")
        require_budget("samples", self.total_samples(curve), self.max_samples, "raise max_samples (--max-samples) to run it anyway")


def progress_bar(total: int, enabled: bool, desc: str = "verify", unit: str = "samples") -> Any:
    """A tqdm bar on stderr, shown only when ``enabled`` and stderr is a terminal.

    Parameters
    ----------
    total
        The count the bar runs to.
    enabled
        Show the bar (still hidden when stderr is not a terminal).
    desc
        The bar's label.
    unit
        What is counted; ``"samples"`` is shown with SI prefixes (k, M).

    Returns
    -------
    tqdm.tqdm
        The bar (disabled when not shown: its ``update`` and ``close`` still work).

    Examples
    --------
    >>> from acvf_design.analysis.verify.options import progress_bar
    >>> bar = progress_bar(100, enabled=False)
    >>> bar.disable, bar.total
    (True, 100)
    >>> bar.update(40)
    >>> bar.close()
    """
    from tqdm import tqdm

    return tqdm(
        total=total, unit=unit, unit_scale=unit == "samples", disable=not (enabled and sys.stderr.isatty()), file=sys.stderr, desc=desc
    )


__all__ = [
    "APPLIES_TO",
    "CURVE_CHUNK",
    "DEFAULT_CHUNK",
    "DEFAULT_E_MIN",
    "DEFAULT_SAMPLES",
    "MAX_MC_STEPS",
    "MAX_SAMPLES",
    "RUN_DURATION_S",
    "VERIFIED_LAWS",
    "VerifyOptions",
    "grid_size",
    "progress_bar",
    "require_verified_law",
]
