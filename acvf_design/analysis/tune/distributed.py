"""A tuning generation evaluated on a Dask ``distributed`` cluster, in chunks, with the local run's numbers.

:class:`DaskEvaluator` connects to a scheduler, sends the :class:`~acvf_design.analysis.tune.objective.TuneProblem`
to every worker once (``scatter(..., broadcast=True)``: each worker unpickles it once and builds the compiled
kernel once, cached on its disk), then evaluates each generation as chunks of candidates, one task each
(:func:`evaluate_chunk`), gathered in order into one :class:`~acvf_design.analysis.tune.objective.Evaluation`.

**Same numbers as the local run.** The batched kernel runs its cases in blocks of
:data:`~acvf_design.codegen.c_kernel.BLOCK` (64), each block one vector loop whose last, partial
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
from acvf_design.codegen.c_kernel import BLOCK as RUN_BLOCK
from acvf_design.errors import ConfigError

#: Chunks per worker aimed at in each generation (so that a slow worker does not hold the generation back).
CHUNKS_PER_WORKER = 2
#: Longest ``--connect-timeout`` accepted (s).
MAX_CONNECT_TIMEOUT_S = 600.0
#: Seconds the scheduler probe may run past the connect timeout (its handshake and one reply).
_PROBE_GRACE_S = 0.5


def check_connect_timeout(timeout: float, option: str = "--connect-timeout") -> float:
    """``timeout`` checked as seconds to wait for a Dask scheduler: more than 0, at most :data:`MAX_CONNECT_TIMEOUT_S`.

    Parameters
    ----------
    timeout
        The seconds asked for.
    option
        How the user gave it, for the message.

    Returns
    -------
    float
        ``timeout`` as a float.

    Raises
    ------
    ConfigError
        For a non-positive, non-finite or too long timeout.

    Examples
    --------
    >>> check_connect_timeout(30)
    30.0
    >>> check_connect_timeout(1e9)
    Traceback (most recent call last):
    ...
    acvf_design.errors.ConfigError: --connect-timeout 1e+09 s is above the limit of 600 s
    """
    if isinstance(timeout, bool) or not isinstance(timeout, int | float):
        raise ConfigError(f"{option} must be a number of seconds, got {timeout!r}")
    if not (math.isfinite(timeout) and timeout > 0):
        raise ConfigError(f"{option} must be positive, got {timeout:g}")
    if timeout > MAX_CONNECT_TIMEOUT_S:
        raise ConfigError(f"{option} {timeout:g} s is above the limit of {MAX_CONNECT_TIMEOUT_S:g} s")
    return float(timeout)


def _probe(address: str, timeout: float) -> None:
    """Ask ``address`` who it is, within ``timeout`` (+ :data:`_PROBE_GRACE_S`), on an event loop of its own.

    ``distributed.Client`` waits without a limit for a listener that accepts the connection but never
    answers, and reads another protocol's reply as a frame length (a ``MemoryError`` of exabytes); this
    handshake is bounded, and what it meets is told apart in one line.
    """
    import asyncio
    import threading

    from distributed.comm import CommClosedError, connect

    outcome: dict[str, Any] = {}

    async def identity() -> Any:
        comm = await connect(address, timeout=timeout)
        try:
            await comm.write({"op": "identity", "reply": True})
            return await comm.read()
        finally:
            comm.abort()

    def run() -> None:
        try:
            outcome["reply"] = asyncio.run(asyncio.wait_for(identity(), timeout + _PROBE_GRACE_S))
        except BaseException as exc:  # reported below, in the caller's thread
            outcome["error"] = exc

    thread = threading.Thread(target=run, name="acvf-dask-probe", daemon=True)
    thread.start()
    thread.join(timeout + 4 * _PROBE_GRACE_S)
    error = outcome.get("error")
    silent = f"{address} accepted the connection but did not answer as a Dask scheduler within {timeout:g} s"
    if thread.is_alive() or isinstance(error, asyncio.TimeoutError):
        raise ConfigError(silent)
    if isinstance(error, ValueError) and "reply" not in outcome and "address" in str(error).lower():
        raise ConfigError(f"{address} is not a Dask scheduler address: {' '.join(str(error).split())}")
    if isinstance(error, OSError) and not isinstance(error, CommClosedError):
        raise ConfigError(f"cannot reach the Dask scheduler at {address}: {' '.join(str(error).split())}")
    if error is not None:
        raise ConfigError(f"{address} is not a Dask scheduler: its reply is not Dask's protocol ({type(error).__name__})")
    reply = outcome.get("reply")
    kind = reply.get("type") if isinstance(reply, dict) else None
    if kind != "Scheduler":
        raise ConfigError(f"{address} is not a Dask scheduler (it says it is {kind or 'something else'})")


def connect_client(address: str, timeout: float, *, need_workers: bool = True) -> Any:
    """A ``distributed.Client`` of the scheduler at ``address``, or a one-line error within about ``timeout`` seconds.

    The address is probed first (:func:`_probe`), so an unreachable host, a listener that is not a Dask
    scheduler and one that never answers are each refused in one line, and no half-made client is left
    for the garbage collector to close (with its "Exception ignored" traceback).

    Parameters
    ----------
    address
        ``tcp://HOST:PORT`` of the scheduler.
    timeout
        Seconds to wait for it, and for its first worker (:func:`check_connect_timeout`).
    need_workers
        Wait up to ``timeout`` for a worker, and refuse a scheduler that has none.

    Returns
    -------
    distributed.Client
        The client (not set as the default one); the caller closes it.

    Raises
    ------
    ConfigError
        When ``distributed`` is missing, the timeout is out of range, or the scheduler cannot be reached,
        is not one, or has no worker in time.

    Examples
    --------
    The timeout is checked before anything is contacted:

    >>> connect_client("tcp://scheduler:8786", timeout=0)
    Traceback (most recent call last):
    ...
    acvf_design.errors.ConfigError: --connect-timeout must be positive, got 0
    """
    timeout = check_connect_timeout(timeout)
    try:
        from distributed import Client
    except ImportError:  # pragma: no cover
        raise ConfigError("--scheduler needs dask.distributed (pip install distributed, or the acvf-design[cluster] extra)") from None
    _probe(address, timeout)
    try:
        client = Client(address, timeout=timeout, set_as_default=False)
    except Exception as exc:  # it answered the probe a moment ago: gone, or overloaded
        raise ConfigError(f"cannot reach the Dask scheduler at {address}: {' '.join(str(exc).split()) or type(exc).__name__}") from None
    try:
        if need_workers:
            try:
                client.wait_for_workers(1, timeout=timeout)
            except TimeoutError:
                raise ConfigError(f"the Dask scheduler at {address} has no workers (waited {timeout:g} s)") from None
    except BaseException:
        client.close()
        raise
    return client


def evaluate_chunk(problem: TuneProblem, gains: dict[str, np.ndarray]) -> Evaluation:
    """What a worker runs: :func:`~acvf_design.analysis.tune.objective.evaluate` of one chunk of candidates.

    Parameters
    ----------
    problem
        The tuning problem (sent to every worker once).
    gains
        ``{name: array of m}``, the chunk's candidates.

    Returns
    -------
    Evaluation
        The chunk's metrics and costs.

    Examples
    --------
    >>> import numpy as np
    >>> from acvf_design.analysis.tune import TuneProblem, scenario_set
    >>> from acvf_design.laws.derive import derive
    >>> from acvf_design.sim.model import Model
    >>> problem = TuneProblem(derive("10*sin(0.05*x)", "proposed"), scenario_set([(0.0, 30.0, 0.0)], [(0.0, 0.0)]),
    ...                       Model(10.0), settle_by=8.0, bank_limit=None, duration=10.0, dt=2e-3)
    >>> evaluate_chunk(problem, {"k": np.array([0.1])}).cost.shape
    (1,)
    """
    return evaluate(problem, gains)


def chunk_candidates(candidates: int, scenarios: int, workers: int) -> int:
    """Candidates per chunk: a whole number of kernel blocks of runs, about :data:`CHUNKS_PER_WORKER` chunks per worker.

    Parameters
    ----------
    candidates
        Candidates in the generation.
    scenarios
        Scenarios each candidate flies.
    workers
        Workers of the cluster.

    Returns
    -------
    int
        Candidates per chunk (``candidates x scenarios`` of a chunk is a multiple of the kernel's block).

    Examples
    --------
    >>> chunk_candidates(30, 1, 2), chunk_candidates(300, 4, 2)
    (64, 80)
    """
    unit = RUN_BLOCK // math.gcd(RUN_BLOCK, max(1, scenarios))
    wanted = max(1, workers) * CHUNKS_PER_WORKER
    return unit * max(1, math.ceil(candidates / (unit * wanted)))


def concatenate(parts: list[Evaluation]) -> Evaluation:
    """Evaluations of consecutive chunks as one (arrays joined along the candidates).

    Parameters
    ----------
    parts
        The chunks' evaluations, in order.

    Returns
    -------
    Evaluation
        One evaluation of every candidate.

    Examples
    --------
    >>> import numpy as np
    >>> from acvf_design.analysis.tune import TuneProblem, scenario_set
    >>> from acvf_design.laws.derive import derive
    >>> from acvf_design.sim.model import Model
    >>> problem = TuneProblem(derive("10*sin(0.05*x)", "proposed"), scenario_set([(0.0, 30.0, 0.0)], [(0.0, 0.0)]),
    ...                       Model(10.0), settle_by=8.0, bank_limit=None, duration=10.0, dt=2e-3)
    >>> one = evaluate_chunk(problem, {"k": np.array([0.1])})
    >>> concatenate([one, one]).cost.shape
    (2,)
    """
    arrays = [f.name for f in dataclasses.fields(Evaluation) if f.name != "bank_source"]
    joined = {name: np.concatenate([getattr(p, name) for p in parts], axis=0) for name in arrays}
    sources = [p.bank_source for p in parts if p.bank_source != "none"]
    return Evaluation(**joined, bank_source=sources[-1] if sources else "none")


class DaskEvaluator:
    """Generations of ``problem`` evaluated on the Dask scheduler at ``address`` (see the module docstring).

    Parameters
    ----------
    problem
        The tuning problem (scattered to every worker once).
    address
        ``tcp://HOST:PORT`` of the scheduler.
    timeout
        Seconds to wait for the scheduler and its first worker.

    Raises
    ------
    ConfigError
        When ``distributed`` is missing, ``timeout`` is not in (0, :data:`MAX_CONNECT_TIMEOUT_S`], or the scheduler
        cannot be reached, is not one, or has no worker within ``timeout`` seconds (:func:`connect_client`).

    Examples
    --------
    >>> from acvf_design.analysis.tune import TuneProblem, scenario_set
    >>> from acvf_design.laws.derive import derive
    >>> from acvf_design.sim.model import Model
    >>> problem = TuneProblem(derive("10*sin(0.05*x)", "proposed"), scenario_set([(0.0, 30.0, 0.0)], [(0.0, 0.0)]),
    ...                       Model(10.0), settle_by=8.0, bank_limit=None, duration=10.0, dt=2e-3)
    >>> DaskEvaluator(problem, "tcp://scheduler:8786", timeout=1e9)
    Traceback (most recent call last):
    ...
    acvf_design.errors.ConfigError: --connect-timeout 1e+09 s is above the limit of 600 s
    """

    def __init__(self, problem: TuneProblem, address: str, timeout: float = 30.0) -> None:
        self.address = address
        self.scenarios = len(problem.cases)
        self.client = connect_client(address, timeout)  # the timeout is checked before anything is tried
        try:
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


__all__ = ["MAX_CONNECT_TIMEOUT_S", "DaskEvaluator", "check_connect_timeout", "connect_client"]
