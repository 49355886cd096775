"""The NumPy path of a sweep's sampled V̇ check, for a machine with no C compiler.

:func:`sample_vdot_numpy` draws exactly the states the compiled sampler draws (the same counter-based
splitmix64 stream of the seed and the sample number, see ``kernel_program.c.j2``), evaluates the same
sampling program (:func:`~acvf_design.analysis.sampling.sampling_program`) with its generated NumPy
function and keeps the same reductions (maximum, first sample of the maximum, non-finite and positive
counts). So its result is that of :func:`~acvf_design.analysis.sampling.sample_vdot` up to the rounding
of NumPy's elementary functions against libm's (about 1e-15 relative; a maximum within that of another
sample could pick the other state). It is slower (about 15 times the kernel's time on one core, Table I path): a fallback.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping
from typing import Any

import numpy as np

from acvf_design.analysis.sampling import SampleResult, sampling_program
from acvf_design.codegen.load import load_program
from acvf_design.errors import ParameterError
from acvf_design.laws.derive import Derivation
from acvf_design.sim.closed_loop import AIRSPEED, WIND_X, WIND_Y
from acvf_design.sim.model import Model

_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_MIX1 = np.uint64(0xBF58476D1CE4E5B9)
_MIX2 = np.uint64(0x94D049BB133111EB)


def uniform(seed: int, counters: np.ndarray) -> np.ndarray:
    """Uniform draws in [0, 1) of the compiled sampler's stream: splitmix64 of ``seed`` and each counter (53-bit mantissa)."""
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
    box: tuple[tuple[float, float], tuple[float, float], tuple[float, float]],
    model: Model | None = None,
    params: Mapping[str, float] | None = None,
    output: str = "vdot",
    seed: int = 0,
    chunk: int = 1 << 15,
) -> SampleResult:
    """:func:`~acvf_design.analysis.sampling.sample_vdot` on NumPy: the same states and reductions (see the module docstring)."""
    model = model or Model()
    if model.a_max is not None or model.bank_limit is not None or model.roll_tau > 0:
        raise ParameterError(
            "sample_vdot samples the commanded course rate (no a_max, bank limit or roll lag); use verify for a turn-limited model"
        )
    program = sampling_program(derivation)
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


__all__ = ["sample_vdot_numpy", "uniform"]
