"""V̇ sampling over millions of states on the compiled kernels, in chunks, with memory that does not grow, and on NumPy.

The sampled program is the derivation's analysis program (``vdot``, ``v2dot``, ``v1dot_manifold``,
...) with the model in front of it: ``v_g`` from the wind triangle of :mod:`acvf_design.sim.model`
and, for an explicit path, ``y = f(x) - e`` so that states are drawn in ``(x, e, chi)`` as
:mod:`acvf_design.analysis.verify` samples them. States come from a counter-based generator inside the
kernel and only the maximum is kept, so a run of 4·10⁶ samples needs no array of that size.

**With a roll lag** (``Model.lagged``) the bank φ is a state and the course rate is the bank's,
χ̇ = (g/v_g) tan φ cos(χ − ψ), not the law's commanded α(χ_c − χ): :func:`lagged_sampling_program` samples
``(x, e, chi, phi)`` and corrects χ̃'s rate, V̇₂ and V̇ by the difference (as
:func:`acvf_design.analysis.verify.evaluate.rate_correction` does for a turn limit), and
:func:`sample_vdot` takes a lagged model with a fourth side of the box for φ (default :func:`bank_range`).
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import sympy as sp

from acvf_design import symbols as sym
from acvf_design.codegen.c_kernel import ProgramKernel, program_kernel
from acvf_design.codegen.load import load_program
from acvf_design.errors import ParameterError
from acvf_design.laws.derive import Derivation
from acvf_design.program import Program
from acvf_design.sim.closed_loop import AIRSPEED, MODEL_PARAMS, WIND_X, WIND_Y, SymbolicNamespace
from acvf_design.sim.model import Model, course_rate, crab_cosine, ground_speed

#: The sampled error coordinate of an explicit path (``y = f(x) - e_sample``).
E_SAMPLE = sym.real("e_sample")
#: The sampled bank of a lagged model (rad), the fourth input of :func:`lagged_sampling_program`.
PHI = sym.real("phi")
#: The analysis outputs a roll lag changes (they carry χ̃'s rate, which is then the bank's course rate minus χ̇_d).
LAGGED_OUTPUTS = ("chi_tilde_dot", "v2dot", "vdot")
#: Bank range (rad) sampled for a lagged model without a bank limit: ±60°, beyond what the laws fly on the
#: bundled scenarios (Table I's proposed law peaks near 53° without a lag, 60° with a 0.5 s lag).
DEFAULT_BANK_RANGE = math.radians(60.0)


def bank_range(model: Model) -> tuple[float, float]:
    """The bank side of a lagged model's sampled box: ±φ_max with a bank limit, else ±:data:`DEFAULT_BANK_RANGE` (rad).

    Parameters
    ----------
    model
        The vehicle model.

    Returns
    -------
    tuple of float
        ``(lo, hi)`` in radians.

    Examples
    --------
    >>> import math
    >>> [round(math.degrees(v)) for v in bank_range(Model(roll_tau=0.5, bank_limit=math.radians(35)))]
    [-35, 35]
    >>> [round(math.degrees(v)) for v in bank_range(Model(roll_tau=0.5))]
    [-60, 60]
    """
    limit = model.bank_limit if model.bank_limit is not None else DEFAULT_BANK_RANGE
    return (-float(limit), float(limit))


def sampling_program(derivation: Derivation) -> Program:
    """The analysis program of ``derivation`` on states ``(x, e, chi)`` (explicit paths) or ``(x, y, chi)``.

    ``v_g`` is the ground speed along ``chi`` (parameters ``model_w_x, model_w_y, model_v_a``).

    Parameters
    ----------
    derivation
        A sliding-mode law on a path (it needs an analysis program).

    Returns
    -------
    Program
        The program the samplers evaluate: inputs ``x, e_sample, chi`` (or ``x, y, chi`` on a curve),
        outputs those of the analysis program (``vdot`` ...).

    Examples
    --------
    >>> from acvf_design.laws.derive import derive
    >>> [s.name for s in sampling_program(derive("10*sin(0.05*x)", "proposed")).inputs]
    ['x', 'e_sample', 'chi']
    """
    analysis = derivation.analysis
    spec = derivation.spec
    w_x, w_y, v_a = WIND_X.symbol, WIND_Y.symbol, AIRSPEED.symbol
    steps: list[tuple[sp.Symbol, sp.Expr]] = []
    if spec.is_curve:
        inputs = (sym.x, sym.y, sym.chi)
    else:
        inputs = (sym.x, E_SAMPLE, sym.chi)
        steps.append((sym.y, spec.expr - E_SAMPLE))
    steps.append((sym.v_g, ground_speed(sym.chi, v_a, w_x, w_y, SymbolicNamespace)))
    return Program(
        name="acvf_vdot_sampler",
        inputs=inputs,
        params=analysis.params + MODEL_PARAMS,
        steps=tuple(steps) + analysis.steps,
        outputs=analysis.outputs,
        header=analysis.header + (f"sampled on ({', '.join(s.name for s in inputs)}) with v_g from the wind triangle",),
    )


def lagged_sampling_program(derivation: Derivation) -> Program:
    """:func:`sampling_program` with the bank φ a fourth input: the closed loop of a roll-lagged model at a given bank.

    The course rate flown is the bank's, :func:`~acvf_design.sim.model.course_rate` with ``phi``; the
    analysis program's χ̃ rate is the commanded one, α(χ_c − χ) − χ̇_d, so the difference
    ``rate_correction`` = (g/v_g) tan φ cos(χ − ψ) − α(χ_c − χ) is added to ``chi_tilde_dot``, ``chi_tilde``
    times it to ``v2dot`` and ``mu chi_tilde`` times it to ``vdot``; e, ė and the manifold outputs do not
    involve the course rate and are unchanged. ``rate_correction`` is also the residual of the reaching
    identity (18): the commanded rate realises dχ̃/dt = −η switch(χ̃/ε) exactly, the bank's in general does not.

    Parameters
    ----------
    derivation
        A sliding-mode law on a path whose analysis program computes the commanded course ``chi_c``.

    Returns
    -------
    Program
        Inputs ``x, e_sample, chi, phi`` (or ``x, y, chi, phi`` on a curve); the analysis outputs, with the
        lagged ``chi_tilde_dot``, ``v2dot`` and ``vdot``, and ``rate_correction``.

    Raises
    ------
    ParameterError
        When the analysis program has no ``chi_c`` step.

    Examples
    --------
    >>> from acvf_design.laws.derive import derive
    >>> program = lagged_sampling_program(derive("10*sin(0.05*x)", "proposed"))
    >>> [s.name for s in program.inputs], program.outputs[-1]
    (['x', 'e_sample', 'chi', 'phi'], 'rate_correction')
    """
    base = sampling_program(derivation)
    by_name = {s.name: s for s, _ in base.steps}
    if "chi_c" not in by_name:
        raise ParameterError(
            f"the analysis program of {derivation.law.name!r} has no commanded course chi_c: its lagged closed loop cannot be sampled"
        )
    renamed = {by_name[name]: sym.real(f"{name}_commanded") for name in LAGGED_OUTPUTS}
    steps = [(renamed.get(s, s), expr.xreplace(renamed)) for s, expr in base.steps]
    w_x, w_y, v_a = WIND_X.symbol, WIND_Y.symbol, AIRSPEED.symbol
    chi, chi_c, v_g = sym.chi, by_name["chi_c"], sym.v_g
    params = {p.name: p.symbol for p in base.params}
    alpha, mu = params["alpha"], params["mu"]
    cos_crab = crab_cosine(chi, v_a, w_x, w_y, SymbolicNamespace)
    flown = course_rate(chi, chi_c, alpha, v_g, None, SymbolicNamespace, cos_crab=cos_crab, phi=PHI)
    correction = sym.real("rate_correction")
    chi_tilde = by_name["chi_tilde"]
    names = {name: by_name[name] for name in LAGGED_OUTPUTS}
    steps += [
        (correction, flown - course_rate(chi, chi_c, alpha, v_g)),
        (names["chi_tilde_dot"], renamed[names["chi_tilde_dot"]] + correction),
        (names["v2dot"], renamed[names["v2dot"]] + chi_tilde * correction),
        (names["vdot"], renamed[names["vdot"]] + mu * chi_tilde * correction),
    ]
    return Program(
        name="acvf_lagged_vdot_sampler",
        inputs=(*base.inputs, PHI),
        params=base.params,
        steps=tuple(steps),
        outputs=(*base.outputs, "rate_correction"),
        header=base.header + ("with a roll lag: the bank phi is an input and chi flies (g / v_g) tan(phi) cos(chi - psi)",),
    )


@dataclass(frozen=True)
class SampleResult:
    """The largest sampled value of one output and where it is.

    Attributes
    ----------
    output
        The sampled output (``vdot`` for the composite V̇ of eq. (23)).
    max
        Its largest value (``None`` if every sample was non-finite).
    state
        The inputs of that sample (``x``, ``e_sample`` or ``y``, ``chi``).
    samples, nonfinite, positive
        Number of samples, of non-finite values and of values above zero.
    seconds
        Wall time of the sampling.

    Examples
    --------
    >>> result = SampleResult("vdot", -0.5, {"x": 1.0, "e_sample": 2.0, "chi": 0.0}, 100, 0, 0, 0.25)
    >>> result.samples_per_s
    400.0
    >>> result.to_dict()["max"]
    -0.5
    """

    output: str
    max: float | None
    state: dict[str, float] | None
    samples: int
    nonfinite: int
    positive: int
    seconds: float

    @property
    def samples_per_s(self) -> float:
        """Samples per second of wall time."""
        return self.samples / self.seconds if self.seconds > 0 else math.inf

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return {
            "output": self.output,
            "max": self.max,
            "state": self.state,
            "samples": self.samples,
            "nonfinite": self.nonfinite,
            "positive": self.positive,
            "seconds": self.seconds,
            "samples_per_s": self.samples_per_s,
        }


def sampler_kernel(derivation: Derivation) -> ProgramKernel:
    """The compiled kernel of :func:`sampling_program` (built once per process).

    Parameters
    ----------
    derivation
        A sliding-mode law on a path (it needs an analysis program).

    Returns
    -------
    ProgramKernel
        The C kernel of the sampling program, with its sampler (``sample_max``); the same object on
        every later call with the same program.

    Raises
    ------
    CompilerUnavailable
        Without a working C compiler.

    Examples
    --------
    >>> from acvf_design.laws.derive import derive
    >>> kernel = sampler_kernel(derive("10*sin(0.05*x)", "proposed"))
    >>> [s.name for s in kernel.program.inputs], kernel.sampler
    (['x', 'e_sample', 'chi'], True)
    """
    return program_kernel(sampling_program(derivation))


def sample_vdot(
    derivation: Derivation,
    samples: int,
    box: tuple[tuple[float, float], ...] = ((-150.0, 150.0), (-40.0, 40.0), (-math.pi, math.pi)),
    model: Model | None = None,
    params: Mapping[str, float] | None = None,
    output: str = "vdot",
    seed: int = 0,
    chunk: int = 1 << 16,
    threads: int | None = None,
) -> SampleResult:
    """The maximum of ``output`` over ``samples`` uniform states of ``box`` (``(x, e, chi)`` for explicit paths).

    Parameters
    ----------
    derivation
        A sliding-mode law on a path (it needs an analysis program).
    samples
        Number of states.
    box
        ``(lo, hi)`` of each sampled coordinate; a lagged model's fourth, the bank φ (rad), defaults to
        :func:`bank_range` when three are given.
    model
        Airspeed and wind (default :class:`~acvf_design.sim.model.Model`); with a roll lag the bank is sampled
        too (:func:`lagged_sampling_program`) and a bank limit only bounds its side.
    params
        Law parameters and ``mu``; defaults are the law's.
    output
        The output sampled (``vdot``: the composite V̇ of eq. (23)).
    seed
        Seed of the kernel's counter-based state generator (the same seed draws the same states).
    chunk
        Samples per call of the kernel (memory is constant whatever ``samples`` is).
    threads
        Kernel threads; ``None`` for ``$ACVF_THREADS`` or every usable core.

    Returns
    -------
    SampleResult
        The largest value, the state where it was drawn, and the non-finite and positive counts.

    Raises
    ------
    ParameterError
        For a model with a turn limit and no roll lag: the sampled program flies the commanded course rate,
        so it would ignore it (:func:`acvf_design.analysis.verify.verify` flies the model's course rate); for
        ``a_max`` with a roll lag.

    Examples
    --------
    >>> from acvf_design.laws.derive import derive
    >>> result = sample_vdot(derive("10*sin(0.05*x)", "proposed"), 1000, seed=0)
    >>> result.samples, result.positive > 0  # the composite V-dot is positive somewhere in the default box
    (1000, True)
    >>> lagged = sample_vdot(derive("10*sin(0.05*x)", "proposed"), 1000, model=Model(roll_tau=0.5), seed=0)
    >>> sorted(lagged.state)  # the bank is sampled too
    ['chi', 'e_sample', 'phi', 'x']
    """
    model = model or Model()
    program, box = _sampled(derivation, model, box)
    kernel = program_kernel(program)
    resolved = derivation.analysis.resolve(params or {})
    wx, wy = model.wind
    values = {**resolved, WIND_X.name: wx, WIND_Y.name: wy, AIRSPEED.name: model.airspeed}
    started = time.perf_counter()
    result = kernel.sample_max(output, box, values, int(samples), seed=seed, chunk=chunk, threads=threads)
    seconds = time.perf_counter() - started
    return SampleResult(output, result["max"], result["state"], result["samples"], result["nonfinite"], result["positive"], seconds)


def _sampled(derivation: Derivation, model: Model, box: Any) -> tuple[Program, tuple[tuple[float, float], ...]]:
    """The program :func:`sample_vdot` samples for ``model`` and the box with its bank side (a lagged model), or the refusal."""
    if model.heading_form:
        raise ParameterError("sample_vdot samples the course form (2)-(3), which is undefined for a wind at or above the airspeed")
    if model.a_max is not None or (model.bank_limit is not None and not model.lagged):
        raise ParameterError(
            "sample_vdot samples the commanded course rate (no a_max, bank limit or roll lag); use verify for a turn-limited model"
            if not model.lagged
            else "sample_vdot samples a roll-lagged model without a_max (the course rate of its bank is not clipped); use verify"
        )
    box = tuple(tuple(float(v) for v in side) for side in box)
    if not model.lagged:
        return sampling_program(derivation), box  # type: ignore[return-value]
    if len(box) == 3:
        box = (*box, bank_range(model))
    return lagged_sampling_program(derivation), box  # type: ignore[return-value]


# ---- the same sampling on NumPy (no C compiler) ----

_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_MIX1 = np.uint64(0xBF58476D1CE4E5B9)
_MIX2 = np.uint64(0x94D049BB133111EB)


def uniform(seed: int, counters: np.ndarray) -> np.ndarray:
    """Uniform draws in [0, 1) of the compiled sampler's stream: splitmix64 of ``seed`` and each counter (53-bit mantissa).

    Parameters
    ----------
    seed
        The stream's seed.
    counters
        The draws' counters (sample number × dimension + coordinate).

    Returns
    -------
    numpy.ndarray
        One draw per counter.

    Examples
    --------
    >>> bool(((uniform(0, np.arange(4)) >= 0) & (uniform(0, np.arange(4)) < 1)).all())
    True
    """
    c = np.asarray(counters, dtype=np.uint64)
    with np.errstate(over="ignore"):
        z = np.uint64(int(seed) % (1 << 64)) + (c + np.uint64(1)) * _GOLDEN
        z = (z ^ (z >> np.uint64(30))) * _MIX1
        z = (z ^ (z >> np.uint64(27))) * _MIX2
    z ^= z >> np.uint64(31)
    return (z >> np.uint64(11)).astype(np.float64) * 2.0**-53


def sample_vdot_numpy(
    derivation: Derivation,
    samples: int,
    box: tuple[tuple[float, float], ...],
    model: Model | None = None,
    params: Mapping[str, float] | None = None,
    output: str = "vdot",
    seed: int = 0,
    chunk: int = 1 << 15,
) -> SampleResult:
    """:func:`sample_vdot` on NumPy, for a machine with no C compiler: the same states and the same reductions.

    The states are the compiled sampler's (the counter-based splitmix64 stream of :func:`uniform`) and
    the program is the same :func:`sampling_program`, evaluated by its generated NumPy function; the
    maximum, the first sample of the maximum and the non-finite and positive counts are kept as the
    kernel keeps them. So the result is that of :func:`sample_vdot` up to the rounding of NumPy's
    elementary functions against libm's (a maximum within that rounding of another sample could pick
    the other state). It is much slower than the kernel: a fallback.

    Parameters
    ----------
    derivation, samples, box, model, params, output, seed
        As :func:`sample_vdot`.
    chunk
        Samples evaluated per NumPy call (memory is constant whatever ``samples`` is).

    Returns
    -------
    SampleResult
        The largest sampled value of ``output``, its state and the counts.

    Raises
    ------
    ParameterError
        For a model :func:`sample_vdot` refuses.

    Examples
    --------
    >>> import math
    >>> from acvf_design.laws.derive import derive
    >>> box = ((-150.0, 150.0), (-40.0, 40.0), (-math.pi, math.pi))
    >>> sample_vdot_numpy(derive("10*sin(0.05*x)", "proposed"), 1000, box).samples
    1000
    """
    model = model or Model()
    program, box = _sampled(derivation, model, box)
    if output not in program.outputs:
        raise KeyError(output)
    fn = load_program(program, "numpy")
    wx, wy = model.wind
    values: dict[str, Any] = {**derivation.analysis.resolve(params or {}), WIND_X.name: wx, WIND_Y.name: wy, AIRSPEED.name: model.airspeed}
    kwargs = {name: float(values[name]) for name in program.param_names}
    names = [s.name for s in program.inputs]
    n_in = len(names)
    lo = [float(b[0]) for b in box]
    span = [float(b[1]) - float(b[0]) for b in box]
    best, best_index, nonfinite, positive = -math.inf, -1, 0, 0
    started = time.perf_counter()
    for first in range(0, int(samples), int(chunk)):
        index = np.arange(first, min(int(samples), first + int(chunk)), dtype=np.uint64)
        states = [lo[d] + span[d] * uniform(seed, index * np.uint64(n_in) + np.uint64(d)) for d in range(n_in)]
        with np.errstate(all="ignore"):
            value = np.broadcast_to(np.asarray(fn(*states, **kwargs)[output], dtype=float), index.shape)
        finite = np.isfinite(value)
        nonfinite += int(index.size - finite.sum())
        positive += int((value[finite] > 0.0).sum())
        if finite.any():
            masked = np.where(finite, value, -np.inf)
            i = int(np.argmax(masked))
            if masked[i] > best:
                best, best_index = float(masked[i]), first + i
    seconds = time.perf_counter() - started
    state = None
    if best_index >= 0:
        c = np.array([best_index * n_in + d for d in range(n_in)], dtype=np.uint64)
        u = uniform(seed, c)
        state = {name: float(lo[d] + span[d] * u[d]) for d, name in enumerate(names)}
    return SampleResult(output, best if best_index >= 0 else None, state, int(samples), nonfinite, positive, seconds)


__all__ = [
    "DEFAULT_BANK_RANGE",
    "LAGGED_OUTPUTS",
    "PHI",
    "SampleResult",
    "bank_range",
    "lagged_sampling_program",
    "sample_vdot",
    "sample_vdot_numpy",
    "sampler_kernel",
    "sampling_program",
]
