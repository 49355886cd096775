"""A tuning generation evaluated on a Dask ``distributed`` cluster, in chunks, with the local run's numbers.

:class:`DaskEvaluator` connects to a scheduler, sends the :class:`~acvf_design.analysis.tune.objective.TuneProblem`
to every worker once (``scatter(..., broadcast=True)``: each worker unpickles it once and builds the compiled
kernel once, cached on its disk), then evaluates each generation as chunks of candidates, one task each
(:func:`evaluate_chunk`), gathered in order into one :class:`~acvf_design.analysis.tune.objective.Evaluation`.

**Same numbers as the local run.** The batched kernel runs its cases in blocks of
:data:`~acvf_design.codegen.c_kernel.source.BLOCK` (64), each block one vector loop whose last, partial
vector is computed apart (scalar libm rather than libmvec), so a run's last bits depend on its place
within its block. A chunk therefore holds a whole number of blocks of runs (``candidates x scenarios``
a multiple of 64; only the last chunk is partial): every run keeps its place, and the costs are equal to
the bit to those of the one local batch, so differential evolution with the same seed takes the same
steps and returns the same gains (tested with a ``LocalCluster``).

**When it pays.** Locally a generation is one batch on every core, some 0.1-1 s for the default
problem (a population of 30, one scenario, 15 s at 2 ms). A Dask round trip costs a few milliseconds
and a chunk is at least 64 runs, so a cluster helps only when a generation is much larger than one
machine does in a second or so (large ``--popsize``, many starts x winds, long horizons) and the workers
are on other machines; workers on this machine only share the cores the local run already uses.
``distributed`` is imported only here (the optional ``cluster`` extra).
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

from acvf_design.analysis.tune.objective import Evaluation, TuneProblem, evaluate
from acvf_design.codegen.c_kernel.source import BLOCK as RUN_BLOCK
from acvf_design.errors import ConfigError

#: Chunks per worker aimed at in each generation (so that a slow worker does not hold the generation back).
CHUNKS_PER_WORKER = 2


def evaluate_chunk(problem: TuneProblem, gains: dict[str, np.ndarray]) -> Evaluation:
    """What a worker runs: :func:`~acvf_design.analysis.tune.objective.evaluate` of one chunk of candidates."""
    return evaluate(problem, gains)


def chunk_candidates(candidates: int, scenarios: int, workers: int) -> int:
    """Candidates per chunk: a whole number of kernel blocks of runs, about :data:`CHUNKS_PER_WORKER` chunks per worker."""
    unit = RUN_BLOCK // math.gcd(RUN_BLOCK, max(1, scenarios))
    wanted = max(1, workers) * CHUNKS_PER_WORKER
    return unit * max(1, math.ceil(candidates / (unit * wanted)))


def concatenate(parts: list[Evaluation]) -> Evaluation:
    """Evaluations of consecutive chunks as one (arrays joined along the candidates)."""
    arrays = [f.name for f in dataclasses.fields(Evaluation) if f.name != "bank_source"]
    joined = {name: np.concatenate([getattr(p, name) for p in parts], axis=0) for name in arrays}
    sources = [p.bank_source for p in parts if p.bank_source != "none"]
    return Evaluation(**joined, bank_source=sources[-1] if sources else "none")


class DaskEvaluator:
    """Generations of ``problem`` evaluated on the Dask scheduler at ``address`` (see the module docstring).

    Raises
    ------
    ConfigError
        When ``distributed`` is missing, or the scheduler cannot be reached (or has no worker) within ``timeout`` seconds.
    """

    def __init__(self, problem: TuneProblem, address: str, timeout: float = 30.0) -> None:
        try:
            from distributed import Client
        except ImportError:  # pragma: no cover
            raise ConfigError("--scheduler needs dask.distributed (pip install distributed, or the acvf-design[cluster] extra)") from None
        if not (math.isfinite(timeout) and timeout > 0):
            raise ConfigError(f"--connect-timeout must be positive, got {timeout:g}")
        self.address = address
        self.scenarios = len(problem.cases)
        try:
            self.client = Client(address, timeout=timeout, set_as_default=False)
        except (OSError, TimeoutError, ValueError) as exc:
            raise ConfigError(f"cannot reach the Dask scheduler at {address}: {' '.join(str(exc).split())}") from None
        try:
            try:
                self.client.wait_for_workers(1, timeout=timeout)
            except TimeoutError:
                raise ConfigError(f"the Dask scheduler at {address} has no workers (waited {timeout:g} s)") from None
            self.workers = max(1, len(self.client.scheduler_info().get("workers", {})))
            self._problem = self.client.scatter(problem, broadcast=True, hash=False)
        except BaseException:
            self.client.close()
            raise
        self.tasks = 0

    def __call__(self, gains: dict[str, np.ndarray]) -> Evaluation:
        """Fly and score ``m`` candidates (``gains``: name -> array of m) on the cluster, in order."""
        m = int(np.size(next(iter(gains.values()))))
        size = chunk_candidates(m, self.scenarios, self.workers)
        futures = [
            self.client.submit(evaluate_chunk, self._problem, {k: np.asarray(v)[lo : lo + size] for k, v in gains.items()}, pure=False)
            for lo in range(0, m, size)
        ]
        self.tasks += len(futures)
        from concurrent.futures import CancelledError

        from distributed import KilledWorker

        try:
            parts = self.client.gather(futures)
        except (OSError, TimeoutError, KilledWorker, CancelledError) as exc:  # a worker or the scheduler lost, not a user error
            raise ConfigError(f"the Dask cluster at {self.address} failed during tuning: {' '.join(str(exc).split())}") from None
        return concatenate(list(parts))

    def close(self) -> None:
        """Close the connection (the cluster keeps running)."""
        self.client.close()

    def describe(self) -> dict[str, Any]:
        """Where the generations ran: the scheduler, its workers and the tasks sent."""
        return {"scheduler": self.address, "workers": self.workers, "tasks": self.tasks}


__all__ = ["CHUNKS_PER_WORKER", "DaskEvaluator", "chunk_candidates", "concatenate", "evaluate_chunk"]
