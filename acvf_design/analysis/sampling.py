"""V̇ sampling over millions of states on the compiled kernels, in chunks, with memory that does not grow.

The sampled program is the derivation's analysis program (``vdot``, ``v2dot``, ``v1dot_manifold``,
...) with the model in front of it: ``v_g`` from the wind triangle of :mod:`acvf_design.sim.model`
and, for an explicit path, ``y = f(x) - e`` so that states are drawn in ``(x, e, chi)`` as
:mod:`acvf_design.analysis.verify` samples them. States come from a counter-based generator inside the
kernel and only the maximum is kept, so a run of 4·10⁶ samples needs no array of that size.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import sympy as sp

from acvf_design import symbols as S
from acvf_design.codegen.c_kernel import ProgramKernel, program_kernel
from acvf_design.errors import ParameterError
from acvf_design.laws.derive import Derivation
from acvf_design.program import Program
from acvf_design.sim.closed_loop import AIRSPEED, MODEL_PARAMS, WIND_X, WIND_Y, SymbolicNamespace
from acvf_design.sim.model import Model, ground_speed

#: The sampled error coordinate of an explicit path (``y = f(x) - e_sample``).
E_SAMPLE = S.real("e_sample")


def sampling_program(derivation: Derivation) -> Program:
    """The analysis program of ``derivation`` on states ``(x, e, chi)`` (explicit paths) or ``(x, y, chi)``.

    ``v_g`` is the ground speed along ``chi`` (parameters ``model_w_x, model_w_y, model_v_a``).
    """
    analysis = derivation.analysis
    spec = derivation.spec
    w_x, w_y, v_a = WIND_X.symbol, WIND_Y.symbol, AIRSPEED.symbol
    steps: list[tuple[sp.Symbol, sp.Expr]] = []
    if spec.is_curve:
        inputs = (S.x, S.y, S.chi)
    else:
        inputs = (S.x, E_SAMPLE, S.chi)
        steps.append((S.y, spec.expr - E_SAMPLE))
    steps.append((S.v_g, ground_speed(S.chi, v_a, w_x, w_y, SymbolicNamespace)))
    return Program(
        name="acvf_vdot_sampler",
        inputs=inputs,
        params=analysis.params + MODEL_PARAMS,
        steps=tuple(steps) + analysis.steps,
        outputs=analysis.outputs,
        header=analysis.header + (f"sampled on ({', '.join(s.name for s in inputs)}) with v_g from the wind triangle",),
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
    """The compiled kernel of :func:`sampling_program` (built once per process)."""
    return program_kernel(sampling_program(derivation))


def sample_vdot(
    derivation: Derivation,
    samples: int,
    box: tuple[tuple[float, float], tuple[float, float], tuple[float, float]] = ((-150.0, 150.0), (-40.0, 40.0), (-math.pi, math.pi)),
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
        ``(lo, hi)`` of each sampled coordinate.
    model
        Airspeed and wind (default :class:`~acvf_design.sim.model.Model`).
    params
        Law parameters and ``mu``; defaults are the law's.
    chunk
        Samples per call of the kernel (memory is constant whatever ``samples`` is).

    Raises
    ------
    ParameterError
        For a model with a turn limit or a roll lag: the sampled program flies the commanded course rate,
        so it would ignore them (:func:`acvf_design.analysis.verify.verify` flies the model's course rate).
    """
    model = model or Model()
    if model.a_max is not None or model.bank_limit is not None or model.roll_tau > 0:
        raise ParameterError(
            "sample_vdot samples the commanded course rate (no a_max, bank limit or roll lag); use verify for a turn-limited model"
        )
    kernel = sampler_kernel(derivation)
    resolved = derivation.analysis.resolve(params or {})
    wx, wy = model.wind
    values = {**resolved, WIND_X.name: wx, WIND_Y.name: wy, AIRSPEED.name: model.airspeed}
    started = time.perf_counter()
    result = kernel.sample_max(output, box, values, int(samples), seed=seed, chunk=chunk, threads=threads)
    seconds = time.perf_counter() - started
    return SampleResult(output, result["max"], result["state"], result["samples"], result["nonfinite"], result["positive"], seconds)
