"""Where a sweep's cases are computed: a local process pool, this process, or a Dask ``distributed`` cluster.

Each executor yields ``(case, outcome)`` pairs as the cases finish; the coordinator
(:func:`acvf_design.sweep.run.run_sweep`) stores them. ``distributed`` is imported only when a
scheduler is named (it is the optional ``cluster`` extra).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Any

from acvf_design.errors import ConfigError
from acvf_design.sweep.compute import compute_case
from acvf_design.sweep.plan import Case


def local_results(cases: Sequence[Case], workers: int) -> Iterable[tuple[Case, dict[str, Any]]]:
    """Results as they finish, from a spawn-based process pool (or this process when ``workers == 0``)."""
    if workers == 0:
        for case in cases:
            yield case, compute_case(case.spec)
        return
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor, as_completed

    pool = ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn"))
    try:
        futures = {pool.submit(compute_case, case.spec): case for case in cases}
        for future in as_completed(futures):
            yield futures[future], future.result()
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


def dask_results(cases: Sequence[Case], address: str, timeout: float = 30.0) -> Iterable[tuple[Case, dict[str, Any]]]:
    """Results as they finish, from a ``dask.distributed`` scheduler at ``address``."""
    try:
        from distributed import Client, as_completed
    except ImportError:  # pragma: no cover
        raise ConfigError("--scheduler needs dask.distributed (pip install distributed, or the acvf-design[cluster] extra)") from None
    try:
        client = Client(address, timeout=timeout, set_as_default=False)
    except (OSError, TimeoutError) as exc:
        raise ConfigError(f"cannot reach the Dask scheduler at {address}: {' '.join(str(exc).split())}") from None
    try:
        futures = {client.submit(compute_case, case.spec, key=f"acvf-case-{case.key}", pure=False): case for case in cases}
        for future in as_completed(futures, loop=client.loop):
            yield futures[future], future.result()
    finally:
        client.close()


__all__ = ["dask_results", "local_results"]
