"""What one case of a sweep computes: closed-loop metrics, the Lyapunov check, the OCP effort bound.

:func:`compute_case` runs in a worker (a process of the local pool, a Dask worker, or the
coordinating process) on a case's spec alone, and never raises: the outcome says whether the case
ended in a result, a user error (stored) or a crash (not stored, retried by the next run).
"""

from __future__ import annotations

import math
import os
import socket
import time
from collections.abc import Mapping
from functools import lru_cache
from typing import Any

from acvf_design.errors import AcvfError
from acvf_design.fileio import jsonable

#: Up to this many starts are flown one by one with the scalar simulator; more go through the batched one.
SCALAR_STARTS = 12


@lru_cache(maxsize=32)
def _derivation(path: str, law: str) -> Any:
    from acvf_design.laws.derive import derive

    return derive(path, law)


def case_starts(spec: Mapping[str, Any]) -> list[tuple[float, float, float]]:
    """The starts ``(x, y, chi)`` (chi in radians) of a case's initial-condition set."""
    ic = spec["initial_conditions"]
    if "starts" in ic:
        return [(float(x), float(y), math.radians(float(c))) for x, y, c in ic["starts"]]
    from acvf_design.analysis.montecarlo import sobol_box

    derivation = _derivation(spec["path"], spec["law"])
    chi = [math.radians(v) for v in ic["chi_deg"]]
    points = sobol_box(int(ic["random"]), [tuple(ic["x"]), tuple(ic["e"]), tuple(chi)], int(ic["seed"]))
    f = derivation.spec.evaluate(points[:, 0])["f"]
    return [(float(x), float(fx - e), float(c)) for (x, e, c), fx in zip(points, f, strict=True)]


def _model(spec: Mapping[str, Any]) -> Any:
    from acvf_design.sim.model import Model

    return Model.from_degrees(spec["airspeed"], spec["wind_speed"], spec["wind_direction_deg"])


def _metrics(spec: Mapping[str, Any]) -> dict[str, Any]:
    import numpy as np

    from acvf_design.sim.simulate import simulate, simulate_batch

    derivation = _derivation(spec["path"], spec["law"])
    model = _model(spec)
    starts = case_starts(spec)
    sim = spec["simulation"]
    if len(starts) <= SCALAR_STARTS:
        results: list[Any] = []
        for start in starts:
            try:
                results.append(
                    simulate(derivation, start=start, model=model, params=spec["params"], duration=sim["duration"], dt=sim["dt"]).metrics
                )
            except AcvfError:
                results.append(None)
    else:
        batch = simulate_batch(
            derivation, starts=np.array(starts), model=model, params=spec["params"], duration=sim["duration"], dt=sim["dt"]
        )
        results = list(batch.metrics)
    settled = [m is not None and m.settled for m in results]
    times = [m.settling_time_s for m in results if m is not None and m.settled]
    efforts = [m.control_effort for m in results if m is not None]
    peaks = [m.peak_accel for m in results if m is not None]
    first = results[0]
    return {
        "starts": len(starts),
        "failed": sum(1 for m in results if m is None),
        "settled_fraction": sum(settled) / len(settled),
        "worst_settling_time_s": max(times) if times and all(settled) else None,
        "max_settling_time_s": max(times) if times else None,
        "mean_settling_time_s": sum(times) / len(times) if times else None,
        "mean_effort": sum(efforts) / len(efforts) if efforts else None,
        "max_effort": max(efforts) if efforts else None,
        "max_peak_accel": max(peaks) if peaks else None,
        "first_settling_time_s": first.settling_time_s if first is not None else None,
        "first_effort": first.control_effort if first is not None else None,
    }


def _verify(spec: Mapping[str, Any]) -> dict[str, Any]:
    from acvf_design.analysis.verify import Box, verify

    v = spec["verify"]
    box = Box(tuple(v["x"]), tuple(v["e"]), (math.radians(v["chi_deg"][0]), math.radians(v["chi_deg"][1])))
    result = verify(
        _derivation(spec["path"], spec["law"]),
        params={**spec["params"], "mu": spec["mu"]},
        model=_model(spec),
        box=box,
        samples=v["samples"],
        seed=v["seed"],
        worst=v["worst"],
        refine=v["refine"],
        certify=v["certify"],
        e_min=v["e_min"],
    ).to_dict()
    c, m, r = result["composite"], result["manifold"], result["reaching"]
    ce = c["counterexample"] or {}
    return {
        "status": result["status"],
        "max_vdot": c["max_vdot"],
        "violation_fraction": c["violation_fraction"],
        "counterexample_x": ce.get("x"),
        "counterexample_y": ce.get("y"),
        "counterexample_chi": ce.get("chi"),
        "region_c": c["region"]["c"],
        "local_mu_threshold": c["local_mu_threshold"],
        "manifold_status": m["status"],
        "manifold_max_vdot": m["max_vdot"],
        "reaching_status": r["status"],
    }


def _ocp(spec: Mapping[str, Any], metrics: Mapping[str, Any]) -> dict[str, Any]:
    from acvf_design.analysis.ocp import OcpProblem, solve_ocp

    o = spec["ocp"]
    settle_by = o["settle_by"]
    duration = spec["simulation"]["duration"]
    if settle_by == "law":
        settle_by = metrics.get("first_settling_time_s")
        if settle_by is None or not (0 < settle_by < duration):
            return {"status": "skipped: the law did not settle from the first start", "effort_best_found": None, "gap": None}
    problem = OcpProblem(spec["path"], float(settle_by), case_starts(spec)[0], _model(spec), horizon=duration, intervals=o["intervals"])
    result = solve_ocp(
        problem, laws=[spec["law"]], law_params={spec["law"]: spec["params"]}, perturbations=o["perturbations"], refine=False
    )
    bound = result.effort_best_found
    effort = metrics.get("first_effort")
    return {
        "status": result.solver_status,
        "settle_by_s": float(settle_by),
        "effort_best_found": bound,
        "gap": effort / bound if effort is not None and bound else None,
    }


def compute_case(spec: Mapping[str, Any]) -> dict[str, Any]:
    """Compute one case; never raises.

    Returns ``{"status": "ok", "result": ...}``, ``{"status": "error", "error": ...}`` for a user
    error (an :class:`~acvf_design.errors.AcvfError`: deterministic, stored, not retried) or
    ``{"status": "crash", ...}`` for anything else (not stored, retried by the next run).
    """
    started = time.perf_counter()
    worker = f"{socket.gethostname()}:{os.getpid()}"
    result: dict[str, Any] = {}
    try:
        if "metrics" in spec["compute"]:
            result["metrics"] = _metrics(spec)
        if "verify" in spec["compute"]:
            result["verify"] = _verify(spec)
        if "ocp" in spec["compute"]:
            try:
                result["ocp"] = _ocp(spec, result.get("metrics", {}))
            except AcvfError as exc:  # an infeasible OCP is a result of the case, not a failure of it
                result["ocp"] = {"status": f"{type(exc).__name__}: {' '.join(str(exc).split())}", "effort_best_found": None, "gap": None}
        status, error = "ok", None
    except AcvfError as exc:
        status, error = "error", f"{type(exc).__name__}: {' '.join(str(exc).split())}"
    except Exception as exc:  # a bug: report it, do not store it, so that a fixed rerun recomputes the case
        status, error = "crash", f"{type(exc).__name__}: {' '.join(str(exc).split())}"
    return {
        "status": status,
        "error": error,
        "result": jsonable(_scalar_leaves(result)) if status == "ok" else None,
        "seconds": time.perf_counter() - started,
        "worker": worker,
    }


def _scalar_leaves(value: Any) -> Any:
    """``value`` with every leaf a JSON scalar, before :func:`~acvf_design.fileio.jsonable` (which maps NaN/inf to None).

    Python ints, bools, text and None stay as they are; any other number (a NumPy scalar, a 0-d
    array) goes through ``float()`` and anything else becomes its text, so a stray object in a result
    is stored as text rather than failing the coordinator's JSON write.
    """
    if isinstance(value, dict):
        return {k: _scalar_leaves(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_scalar_leaves(v) for v in value]
    if value is None or isinstance(value, (bool, str, int)):
        return value
    try:
        return float(value)
    except (TypeError, ValueError):
        return str(value)


__all__ = ["SCALAR_STARTS", "case_starts", "compute_case"]
