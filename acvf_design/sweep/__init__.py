"""Parameter sweeps: plan → run → store, resumable, process-parallel or on a Dask cluster.

A TOML configuration names a **design** (a grid, or random draws) over gains (k, η, ε, μ, α), airspeed,
wind speed and direction, paths, laws and initial-condition sets, and **what to compute** per case
(``metrics`` of closed-loop runs, ``verify`` of the Lyapunov claims, the ``ocp`` effort bound, ``fly``: a
flight on a JSBSim 6-DoF airframe beside the kinematic model).

- **Config** (:mod:`~acvf_design.sweep.config`): the TOML read and checked into a :class:`SweepConfig`,
  every error one line naming the key and its line; its design expanded into :class:`Case` objects, each
  keyed by the SHA-256 of its canonical parameters (what is computed and how, never labels), duplicates merged.
- **Compute** (:mod:`~acvf_design.sweep.compute`): what a batch of cases computes, in a worker, never
  raising: a registry of computes by name, each flying or sampling a whole batch on one compiled kernel.
- **Run** (:mod:`~acvf_design.sweep.run`, :mod:`~acvf_design.sweep.executors`): only the cases whose key
  is not in the store are grouped into batches (same path, law, model options and simulation) and
  submitted — to a local ``ProcessPoolExecutor``, to a ``dask.distributed`` scheduler
  (``scheduler="tcp://host:port"``), or in this process (``workers=0``).
- **Store** (:mod:`~acvf_design.sweep.store`): SQLite in WAL mode; each finished case is written in its
  own transaction, by the coordinating process only. ``kill -9`` at any moment loses at most the cases
  in flight; the store is never half-written, and a rerun computes exactly the missing cases. Runs that
  share a store claim the cases they compute (a lease per case), so each case is computed once; a run
  waits for the cases another live run holds, and takes over those of a dead or expired one. Its cases
  export to CSV and Parquet, one row per case, parameters and results flattened.

:mod:`~acvf_design.sweep.stability_map` is a study built on the sweep: maps over gains and winds.
"""

from acvf_design.sweep.compute import COMPUTES, case_starts, compute_batch, compute_case
from acvf_design.sweep.config import EXAMPLE_CONFIG, Case, SweepConfig, case_key, config_from_dict, load_config, parse_config, plan
from acvf_design.sweep.run import SweepInterrupted, SweepSummary, run_sweep
from acvf_design.sweep.stability_map import StabilityMaps, stability_maps
from acvf_design.sweep.store import SweepStore, export_rows, export_sweep, flatten_row

__all__ = [
    "COMPUTES",
    "EXAMPLE_CONFIG",
    "Case",
    "StabilityMaps",
    "SweepConfig",
    "SweepInterrupted",
    "SweepStore",
    "SweepSummary",
    "case_key",
    "case_starts",
    "compute_batch",
    "compute_case",
    "config_from_dict",
    "export_rows",
    "export_sweep",
    "flatten_row",
    "load_config",
    "parse_config",
    "plan",
    "run_sweep",
    "stability_maps",
]
