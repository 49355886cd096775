"""Gain design by optimisation: any law's gains tuned for least effort subject to settling and bank limits.

- :mod:`~acvf_design.analysis.tune.space` — which gains, their bounds (searched in log10);
- :mod:`~acvf_design.analysis.tune.objective` — the scenario set, the penalised cost, a population as one batch;
- :mod:`~acvf_design.analysis.tune.optimiser` — :func:`tune`: differential evolution, the final check at the
  simulator's step, and what it returns (:class:`TuneResult`);
- :mod:`~acvf_design.analysis.tune.distributed` — a generation in chunks on a Dask cluster (``scheduler=``), the local run's numbers.
"""

from __future__ import annotations

from acvf_design.analysis.tune.objective import TuneCase, TuneProblem, evaluate, scenario_set
from acvf_design.analysis.tune.optimiser import CHECK_DT, TUNE_DT, CaseCheck, TuneResult, tune
from acvf_design.analysis.tune.space import BOUNDS, GainSpace, gain_space

__all__ = [
    "BOUNDS",
    "CHECK_DT",
    "TUNE_DT",
    "CaseCheck",
    "GainSpace",
    "TuneCase",
    "TuneProblem",
    "TuneResult",
    "evaluate",
    "gain_space",
    "scenario_set",
    "tune",
]
