"""Gain design by optimisation: any law's gains tuned for least effort subject to settling and bank limits.

- :mod:`~acvf_design.analysis.tune.space` — which gains, their bounds (searched in log10);
- :mod:`~acvf_design.analysis.tune.objective` — the scenario set, the penalised cost, a population as one batch;
- :mod:`~acvf_design.analysis.tune.optimiser` — differential evolution and the final check at the simulator's step;
- :mod:`~acvf_design.analysis.tune.distributed` — a generation in chunks on a Dask cluster (``scheduler=``), the local run's numbers;
- :mod:`~acvf_design.analysis.tune.result` — :class:`TuneResult`.
"""

from __future__ import annotations

from acvf_design.analysis.tune.objective import TuneCase, TuneProblem, evaluate, scenario_set
from acvf_design.analysis.tune.optimiser import CHECK_DT, TUNE_DT, check_cases, realised_peak_bank, tune
from acvf_design.analysis.tune.result import CaseCheck, TuneResult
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
    "check_cases",
    "evaluate",
    "gain_space",
    "realised_peak_bank",
    "scenario_set",
    "tune",
]
