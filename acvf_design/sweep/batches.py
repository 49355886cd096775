"""Cases into batches: grouped by what selects a compiled kernel, split to keep every worker busy.

Cases with the same path, law, model options, simulation and computes share one compiled closed-loop
kernel and one sampling kernel, so a group is flown as one batch (:func:`acvf_design.sweep.compute.compute_batch`);
a group is split where it holds more work than :data:`BATCH_STEPS` RK4 steps, or where there are
fewer batches than workers (a 6-DoF flight of ``fly`` counts as RK4 steps of the same cost, so a
60 s flight is a batch of its own). A batch is the unit a worker gets and the unit a ``kill -9`` can lose;
each of its cases is still stored in its own transaction.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from typing import Any

from acvf_design.sweep.fly import flight_cost
from acvf_design.sweep.plan import Case

#: RK4 steps (starts × steps, over the batch's cases) above which a group is split: about half a second of one
#: core, so that a batch's fixed cost (its kernel's set-up, some 50 ms) stays small and a kill loses little.
BATCH_STEPS = 4_000_000
#: Batches per worker aimed at (so a slow batch does not hold the others back).
BATCHES_PER_WORKER = 2


def group_key(spec: Mapping[str, Any]) -> str:
    """What selects a batch's kernels: path, law, model options, simulation, computes and their options (never the gains or winds)."""
    shared = {
        "path": spec["path"],
        "law": spec["law"],
        "model": spec.get("model", {}),
        "simulation": spec["simulation"],
        "compute": spec["compute"],
        "params": sorted(spec["params"]),
    }
    return json.dumps(shared, sort_keys=True)


def case_steps(spec: Mapping[str, Any]) -> int:
    """RK4 steps of a case's metrics (starts × steps), 0 when it flies nothing on the kernel."""
    if "metrics" not in spec["compute"]:
        return 0
    ic = spec["initial_conditions"]
    starts = len(ic["starts"]) if "starts" in ic else int(ic["random"])
    sim = spec["simulation"]
    return starts * max(1, math.ceil(sim["duration"] / sim["dt"]))


def case_work(spec: Mapping[str, Any]) -> int:
    """What a case costs in RK4 steps: :func:`case_steps` plus its 6-DoF flight in RK4-step equivalents (at least 1)."""
    return max(1, case_steps(spec) + flight_cost(spec))


def make_batches(cases: Sequence[Case], workers: int = 1) -> list[list[Case]]:
    """The cases grouped by :func:`group_key` and split (see the module docstring), in plan order within each batch."""
    groups: dict[str, list[Case]] = {}
    for case in cases:
        groups.setdefault(group_key(case.spec), []).append(case)
    total = sum(case_work(c.spec) for c in cases)
    wanted = max(1, workers) * BATCHES_PER_WORKER if workers > 1 else 1
    limit = max(1, min(BATCH_STEPS, math.ceil(total / wanted)))
    batches: list[list[Case]] = []
    for members in groups.values():
        batch: list[Case] = []
        work = 0
        for case in members:
            steps = case_work(case.spec)
            if batch and work + steps > limit:
                batches.append(batch)
                batch, work = [], 0
            batch.append(case)
            work += steps
        if batch:
            batches.append(batch)
    batches.sort(key=lambda b: -sum(case_work(c.spec) for c in b))  # largest first
    return batches


__all__ = ["BATCHES_PER_WORKER", "BATCH_STEPS", "case_steps", "case_work", "group_key", "make_batches"]
