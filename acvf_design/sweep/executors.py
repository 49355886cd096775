"""Where a sweep's batches are computed: a local process pool, this process, or a Dask ``distributed`` cluster.

Each executor yields ``(case, outcome)`` pairs, a finished batch at a time; the coordinator
(:func:`acvf_design.sweep.run.run_sweep`) stores them, one transaction per case. ``distributed`` is
imported only when a scheduler is named (it is the optional ``cluster`` extra).

Local workers die with their coordinator: each asks the kernel for ``SIGKILL`` when its parent dies
(``prctl(PR_SET_PDEATHSIG)`` on Linux) and also runs a watchdog thread that exits when the parent pid
changes (every other system, and a parent that dies before the ``prctl``). Workers ignore ``SIGINT``,
so Ctrl-C reaches the coordinator alone, which stops them.
"""

from __future__ import annotations

import os
import signal
import sys
import threading
import time
from collections.abc import Iterable, Sequence
from typing import Any

from acvf_design.sweep.compute import compute_batch
from acvf_design.sweep.config import Case
from acvf_design.workload import cap_jobs, usable_cores

#: How often (s) a worker's watchdog checks that its parent is alive.
WATCHDOG_PERIOD_S = 0.5
_PR_SET_PDEATHSIG = 1


def _die_with_parent(parent: int) -> None:
    """Arrange for this process to end when ``parent`` does (see the module docstring)."""
    if sys.platform.startswith("linux"):
        try:
            import ctypes

            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
        except (OSError, AttributeError):  # pragma: no cover - no prctl: the watchdog alone
            pass
    if os.getppid() != parent:  # the parent died before the prctl took effect
        os._exit(1)

    def watch() -> None:
        while True:
            time.sleep(WATCHDOG_PERIOD_S)
            if os.getppid() != parent:
                os._exit(1)

    threading.Thread(target=watch, name="acvf-parent-watchdog", daemon=True).start()


def worker_init(parent: int, threads: int) -> None:
    """Initializer of a local worker: die with ``parent``, leave Ctrl-C to it, run the kernels on ``threads`` threads.

    Parameters
    ----------
    parent
        The coordinator's process id.
    threads
        Kernel threads of this worker (``$ACVF_THREADS``; at least 1).

    Examples
    --------
    It changes the process it runs in (signals, environment), so here it runs in a child:

    >>> import subprocess, sys
    >>> code = "import os; from acvf_design.sweep.executors import worker_init; worker_init(os.getppid(), 0); print(os.environ['ACVF_THREADS'])"
    >>> subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    '1\\n'
    """
    _die_with_parent(parent)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    os.environ["ACVF_THREADS"] = str(max(1, threads))


def _pairs(batch: Sequence[Case], outcomes: Sequence[dict[str, Any]]) -> Iterable[tuple[Case, dict[str, Any]]]:
    yield from zip(batch, outcomes, strict=True)


def local_workers(workers: int, batches: int) -> int:
    """Local worker processes for ``workers`` asked for: 0 stays 0 (this process), else at most one per batch and two per core.

    Parameters
    ----------
    workers
        The processes asked for (``--workers``); 0 computes in this process.
    batches
        The batches there are to share out.

    Returns
    -------
    int
        The processes to start (0: none).

    Raises
    ------
    ParameterError
        For a negative or non-integer count.

    Examples
    --------
    >>> local_workers(1000, 2)
    2
    >>> local_workers(0, 3)
    0
    """
    if workers == 0 and not isinstance(workers, bool):
        return 0
    return cap_jobs(workers, max(1, batches), option="--workers")


def local_results(batches: Sequence[Sequence[Case]], workers: int) -> Iterable[tuple[Case, dict[str, Any]]]:
    """Results a batch at a time, from a spawn-based process pool (or this process when ``workers == 0``).

    The pool has :func:`local_workers` processes: never more than the batches or twice the usable cores.
    Stopping the iteration early (Ctrl-C, ``close()``) kills the workers without waiting for their batches.

    Parameters
    ----------
    batches
        The batches of cases (:func:`acvf_design.sweep.run.make_batches`).
    workers
        The processes asked for; 0 computes in this process.

    Yields
    ------
    tuple of (Case, dict)
        Each case of a finished batch and its outcome (:func:`acvf_design.sweep.compute.compute_batch`).

    Examples
    --------
    >>> from acvf_design.sweep.config import parse_config, plan
    >>> cases = plan(parse_config("[parameters]\\nk = [0.08, 0.12]\\n[simulation]\\nduration = 1.0\\n"))
    >>> [(case.spec["params"]["k"], outcome["status"]) for case, outcome in local_results([cases], workers=0)]
    [(0.08, 'ok'), (0.12, 'ok')]
    """
    workers = local_workers(workers, len(batches))
    if workers == 0:
        for batch in batches:
            yield from _pairs(batch, compute_batch([c.spec for c in batch]))
        return
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor, as_completed

    threads = max(1, usable_cores() // workers)
    pool = ProcessPoolExecutor(
        max_workers=workers, mp_context=multiprocessing.get_context("spawn"), initializer=worker_init, initargs=(os.getpid(), threads)
    )
    finished = False
    try:
        futures = {pool.submit(compute_batch, [c.spec for c in batch]): batch for batch in batches}
        for future in as_completed(futures):
            yield from _pairs(futures[future], future.result())
        finished = True
    finally:
        if finished:
            pool.shutdown(wait=True)
        else:  # interrupted (Ctrl-C, an error, the consumer stopped): stop the workers now, do not wait for their batches
            processes = list(getattr(pool, "_processes", {}).values())
            pool.shutdown(wait=False, cancel_futures=True)
            for process in processes:
                if process.is_alive():
                    process.kill()
            for process in processes:
                process.join(timeout=5)


def dask_results(batches: Sequence[Sequence[Case]], address: str, timeout: float = 30.0) -> Iterable[tuple[Case, dict[str, Any]]]:
    """Results a batch at a time, from a ``dask.distributed`` scheduler at ``address``.

    Parameters
    ----------
    batches
        The batches of cases.
    address
        The scheduler, ``"tcp://host:port"``.
    timeout
        Seconds to wait for the scheduler and a worker.

    Returns
    -------
    Iterable of tuple of (Case, dict)
        Each case of a finished batch and its outcome.

    Notes
    -----
    ``timeout`` is checked now (:func:`~acvf_design.analysis.tune.distributed.check_connect_timeout`: at
    most 600 s); the scheduler is reached when the results are first asked for
    (:func:`~acvf_design.analysis.tune.distributed.connect_client`: an unreachable address, a listener that
    is not a Dask scheduler, or one without a worker within ``timeout`` is a one-line :class:`~acvf_design.errors.ConfigError`).

    Examples
    --------
    A timeout above the limit is refused at once, before any scheduler is reached:

    >>> from acvf_design.errors import ConfigError
    >>> try:
    ...     dask_results([], "tcp://127.0.0.1:8786", timeout=1e6)
    ... except ConfigError as exc:
    ...     print(exc)
    --connect-timeout 1e+06 s is above the limit of 600 s
    """
    from acvf_design.analysis.tune.distributed import check_connect_timeout

    return _dask_stream(batches, address, check_connect_timeout(timeout))


def _dask_stream(batches: Sequence[Sequence[Case]], address: str, timeout: float) -> Iterable[tuple[Case, dict[str, Any]]]:
    from acvf_design.analysis.tune.distributed import connect_client

    client = connect_client(address, timeout)
    from distributed import as_completed

    try:
        futures = {
            client.submit(compute_batch, [c.spec for c in batch], key=f"acvf-batch-{batch[0].key}-{len(batch)}", pure=False): batch
            for batch in batches
        }
        for future in as_completed(futures, loop=client.loop):
            yield from _pairs(futures[future], future.result())
    finally:
        client.close()


__all__ = ["dask_results", "local_results", "local_workers", "worker_init"]
