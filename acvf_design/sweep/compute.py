"""What a sweep computes, a batch of cases at a time: the registry of computes and :func:`compute_batch`.

A batch is a list of case specs of one group (same path, law, model options and simulation: see
:func:`acvf_design.sweep.run.make_batches`), so each compute flies or samples the whole batch through one
compiled kernel: ``metrics`` runs every start of every case as one call of
:func:`~acvf_design.sim.simulate.simulate_batch` (per-start gains, wind and airspeed as arrays),
``verify`` samples the composite V̇ of each case on the compiled sampling kernel
(:func:`~acvf_design.analysis.sampling.sample_vdot`; without a C compiler the same states on NumPy,
:func:`~acvf_design.analysis.sampling.sample_vdot_numpy`), ``ocp`` solves one problem per case, and
``fly`` flies each case on a JSBSim airframe (not a kernel compute, so its batches go to processes or
Dask workers).

**The fly compute.** A case is flown by :func:`acvf_design.sixdof.guided_flight.fly` from the first start
of its initial-condition set, in its wind, on the airframe and at the airspeed of the config's ``[fly]``
table. A sweep's cases are designed at their own ``airspeed`` (10 m/s by default); ``scale = "auto"`` (the
default) flies them at the airframe's speed V by dynamic similarity, s = (V / airspeed)² (path, start and
gains scaled by :mod:`acvf_design.sixdof.scaling`); ``scale = "none"`` flies the path as written. The
metrics of both runs (settling to ±2 m and ±5 m, the error after settling and over the last third, the
bank, and on the airframe the altitude, airspeed and sideslip excursions) are stored flat, ``sixdof_*``
and ``kinematic_*``. A flight that the airframe cannot fly (the trim fails, it loses its altitude, the
guidance is undefined where it flies) is a result of the case: its ``status`` names the error and its
metrics are ``None``.

**Adding a compute**: write ``def _name(specs, results) -> list`` returning one entry per spec (a
JSON-ready dict, or the exception that case raised), and register it in :data:`COMPUTES` (its order is
the order the computes run in; ``results`` holds what the earlier computes returned for each case). The
config accepts ``compute = ["name"]`` from then on (its choices are this registry's keys); options of the
compute are a ``[name]`` table, listed in ``acvf_design.sweep.config._TOP_LEVEL``, checked into the
:class:`~acvf_design.sweep.config.SweepConfig` and copied into each case spec by
:func:`acvf_design.sweep.config.plan` (as ``verify``, ``ocp`` and ``fly`` are), so that they are part of
the case key. A compute that needs another kernel per model option needs nothing more: batches are
grouped by path, law, model options and simulation already.

:func:`compute_batch` runs in a worker (a process of the local pool, a Dask worker, or the coordinating
process) and never raises: each case's outcome says whether it ended in a result, a user error (stored)
or a crash (not stored, retried by the next run). A compute that fails for a whole batch is rerun case by
case, so one bad case does not take its batch with it.
"""

from __future__ import annotations

import dataclasses
import math
import os
import socket
import threading
import time
from collections.abc import Callable, Mapping, Sequence
from functools import lru_cache
from typing import Any

from acvf_design.errors import AcvfError, ParameterError, PathDomainError
from acvf_design.fileio import jsonable
from acvf_design.sim.metrics import SETTLING_BAND

#: One compute: ``(specs, results) -> one entry per spec`` (a dict, or the exception of that case).
BatchCompute = Callable[[Sequence[Mapping[str, Any]], Sequence[Mapping[str, Any]]], list[Any]]


@lru_cache(maxsize=32)
def _derivation(path: str, law: str) -> Any:
    from acvf_design.laws.derive import derive

    return derive(path, law)


def case_starts(spec: Mapping[str, Any]) -> list[tuple[float, float, float]]:
    """The starts ``(x, y, chi)`` (chi in radians) of a case's initial-condition set.

    Parameters
    ----------
    spec
        A case spec (:attr:`acvf_design.sweep.config.Case.spec`): its listed starts, or ``random`` Sobol
        starts in its ``(x, e, chi_deg)`` box about the path.

    Returns
    -------
    list of tuple of float
        ``(x, y, chi)``: m, m, rad.

    Examples
    --------
    >>> case_starts({"initial_conditions": {"starts": [[-100.0, -20.0, 90.0]]}})
    [(-100.0, -20.0, 1.5707963267948966)]
    """
    ic = spec["initial_conditions"]
    if "starts" in ic:
        return [(float(x), float(y), math.radians(float(c))) for x, y, c in ic["starts"]]
    from acvf_design.analysis.sobol import sobol_box

    derivation = _derivation(spec["path"], spec["law"])
    chi = [math.radians(v) for v in ic["chi_deg"]]
    points = sobol_box(int(ic["random"]), [tuple(ic["x"]), tuple(ic["e"]), tuple(chi)], int(ic["seed"]))
    f = derivation.spec.evaluate(points[:, 0])["f"]
    return [(float(x), float(fx - e), float(c)) for (x, e, c), fx in zip(points, f, strict=True)]


def model_of(spec: Mapping[str, Any]) -> Any:
    """The :class:`~acvf_design.sim.model.Model` of a case: airspeed, wind and the model options it gives.

    Parameters
    ----------
    spec
        A case spec: ``airspeed``, ``wind_speed``, ``wind_direction_deg`` and optional ``model`` options
        (``a_max``, ``bank_limit_deg``, ``roll_tau_s``, ``roll_rate_limit_deg_s``, ``roll_delay_s``).

    Returns
    -------
    Model
        The vehicle and wind of the case.

    Examples
    --------
    >>> model_of({"airspeed": 10.0, "wind_speed": 5.0, "wind_direction_deg": 90.0}).wind_speed
    5.0
    """
    from acvf_design.sim.model import Model

    options = dict(spec.get("model", {}))
    extra: dict[str, Any] = {}
    if options.get("a_max") is not None:
        extra["a_max"] = float(options["a_max"])
    if options.get("bank_limit_deg") is not None:
        extra["bank_limit"] = math.radians(float(options["bank_limit_deg"]))
    if options.get("roll_tau_s") is not None:
        extra["roll_tau"] = float(options["roll_tau_s"])
    if options.get("roll_rate_limit_deg_s") is not None:
        extra["roll_rate_limit"] = math.radians(float(options["roll_rate_limit_deg_s"]))
    if options.get("roll_delay_s") is not None:
        extra["roll_delay"] = float(options["roll_delay_s"])
    return Model(
        airspeed=float(spec["airspeed"]),
        wind_speed=float(spec["wind_speed"]),
        wind_direction=math.radians(spec["wind_direction_deg"]),
        **extra,
    )


def _summarise(results: Sequence[Any], stops: Sequence[str | None] | None = None, refused: str = "") -> dict[str, Any] | PathDomainError:
    """A case's metrics entry from the metrics of its starts (None where a start has none), or the error of a case whose every run stopped.

    ``stops`` gives, per start, why its run stopped (the simulation's reason: it entered a region where the
    path is undefined, or a value was not finite), else None; a start without metrics and without a stop
    reason was refused before it was flown (it lies off the path's domain; ``refused`` says why). A case where no
    start has metrics is a :class:`~acvf_design.errors.PathDomainError` with the first stop reason, or the
    refusal (stored as the case's error); where only some runs stopped or were refused the case is a result,
    with ``failed``, ``runs_stopped`` and the first ``stop_reason``.
    """
    stops = list(stops) if stops is not None else [None] * len(results)
    reasons = [r for m, r in zip(results, stops, strict=True) if m is None and r]
    if all(m is None for m in results):
        if reasons:
            return PathDomainError(f"every run of the case stopped ({len(reasons)} of {len(results)} starts flown): {reasons[0]}")
        return PathDomainError(f"no start of the case could be flown: {refused or 'every start lies where the path is undefined'}")
    settled = [m is not None and m.settled for m in results]
    times = [m.settling_time_s for m in results if m is not None and m.settled]
    efforts = [m.control_effort for m in results if m is not None]
    peaks = [m.peak_accel for m in results if m is not None]
    first = results[0]
    return {
        "starts": len(results),
        "failed": sum(1 for m in results if m is None),
        "runs_stopped": len(reasons),
        "stop_reason": reasons[0] if reasons else None,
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


def _simulate(spec: Mapping[str, Any], starts: Any, params: Mapping[str, Any], wind: Any, airspeed: Any) -> Any:
    from acvf_design.sim.simulate import simulate_batch

    sim = spec["simulation"]
    derivation = _derivation(spec["path"], spec["law"])
    return simulate_batch(
        derivation,
        starts=starts,
        model=model_of(spec),
        params=params,
        duration=sim["duration"],
        dt=sim["dt"],
        wind=wind,
        airspeed=airspeed,
        band=sim.get("band", SETTLING_BAND),
    )


def _metrics_one(spec: Mapping[str, Any]) -> dict[str, Any] | AcvfError:
    """One case flown on its own, start by start where the batch as a whole is refused (a start off the path's domain).

    A refusal of the case as a whole (a horizon above the step limit, wind at or above the airspeed) is returned
    as the case's error, not turned into a case without metrics.
    """
    starts = case_starts(spec)
    model = model_of(spec)
    try:
        batch = _simulate(spec, starts, spec["params"], model.wind, None)
        return _summarise(list(batch.metrics), list(batch.failures))
    except PathDomainError as exc:
        if len(starts) == 1:
            return _summarise([None], refused=" ".join(str(exc).split()))
    except AcvfError as exc:
        return exc
    out, stops, refusal = [], [], ""
    for start in starts:
        try:
            one = _simulate(spec, [start], spec["params"], model.wind, None)
        except PathDomainError as exc:
            out.append(None)
            stops.append(None)
            refusal = refusal or " ".join(str(exc).split())
        except AcvfError as exc:
            return exc
        else:
            out.append(one.metrics[0])
            stops.append(one.failures[0])
    return _summarise(out, stops, refused=refusal)


def _metrics(specs: Sequence[Mapping[str, Any]], results: Sequence[Mapping[str, Any]]) -> list[Any]:
    """Closed-loop metrics: every start of every case of the batch in one kernel run."""
    import numpy as np

    if len(specs) == 1:
        return [_metrics_one(specs[0])]
    per_case = [case_starts(s) for s in specs]
    counts = [len(s) for s in per_case]
    starts = np.array([start for group in per_case for start in group], dtype=float)
    models = [model_of(s) for s in specs]
    names = list(specs[0]["params"])
    if any(list(s["params"]) != names for s in specs):
        raise ValueError("a batch mixes cases with different law parameters")
    params = {name: np.repeat([float(s["params"][name]) for s in specs], counts) for name in names}
    wind = tuple(np.repeat([m.wind[i] for m in models], counts) for i in (0, 1))
    airspeed = np.repeat([m.airspeed for m in models], counts)
    try:
        batch = _simulate(specs[0], starts, params, wind, airspeed)
    except AcvfError:  # e.g. one case's start off the path's domain: fly each case alone
        return [_metrics_one(s) for s in specs]
    metrics, stops = list(batch.metrics), list(batch.failures)
    out, lo = [], 0
    for n in counts:
        out.append(_summarise(metrics[lo : lo + n], stops[lo : lo + n]))
        lo += n
    return out


def _verify_one(spec: Mapping[str, Any]) -> dict[str, Any]:
    import numpy as np

    v = spec["verify"]
    if v.get("method", "sample") == "full":
        return _verify_full(spec)
    from acvf_design.analysis.sampling import sample_vdot
    from acvf_design.codegen.compiler import CompilerUnavailable, warn_fallback

    derivation = _derivation(spec["path"], spec["law"])
    if derivation.spec.is_curve:
        raise ParameterError(f"sweep verify samples explicit paths y = f(x) over (x, e, chi); '{spec['path']}' is a curve")
    derivation.spec.evaluate(np.linspace(v["x"][0], v["x"][1], 257))  # a path undefined in the box fails by name
    box = (tuple(v["x"]), tuple(v["e"]), (math.radians(v["chi_deg"][0]), math.radians(v["chi_deg"][1])))
    args = (derivation, int(v["samples"]), box, model_of(spec), {**spec["params"], "mu": spec["mu"]}, "vdot", int(v["seed"]))
    method = "composite V-dot of eq. (23) at uniform random states of the box, on the compiled sampling kernel"
    try:
        result = sample_vdot(*args, threads=1)
    except CompilerUnavailable as exc:  # no C compiler: the same states on NumPy, with the kernels' one-line warning
        from acvf_design.analysis.sampling import sample_vdot_numpy

        warn_fallback(str(exc))
        result = sample_vdot_numpy(*args)
        method = "composite V-dot of eq. (23) at uniform random states of the box, on NumPy (no C compiler)"
    if result.nonfinite:
        raise PathDomainError(
            f"the composite V-dot of {spec['law']!r} on '{spec['path']}' is not finite at {result.nonfinite} sampled states"
        )
    state = result.state or {}
    x, e = state.get("x"), state.get("e_sample")
    y = float(derivation.spec.evaluate(np.array([x]))["f"][0] - e) if x is not None and e is not None else None
    return {
        "method": method,
        "status": "positive V-dot sampled" if result.positive else "no positive V-dot sampled",
        "samples": result.samples,
        "max_vdot": result.max,
        "positive_samples": result.positive,
        "positive_fraction": result.positive / result.samples if result.samples else None,
        "argmax_x": x,
        "argmax_y": y,
        "argmax_e": e,
        "argmax_chi": state.get("chi"),
    }


def _verify_full(spec: Mapping[str, Any]) -> dict[str, Any]:
    """``[verify] method = "full"``: :func:`acvf_design.analysis.verify.verify` of the case (refinement and certificate as configured)."""
    from acvf_design.analysis.verify import Box, VerifyOptions, verify

    v = spec["verify"]
    box = Box(tuple(v["x"]), tuple(v["e"]), (math.radians(v["chi_deg"][0]), math.radians(v["chi_deg"][1])))
    options = VerifyOptions(
        samples=v["samples"], seed=v["seed"], worst=v["worst"], refine=v["refine"], certify=v["certify"], e_min=v["e_min"]
    )
    result = verify(
        _derivation(spec["path"], spec["law"]), params={**spec["params"], "mu": spec["mu"]}, model=model_of(spec), box=box, options=options
    ).to_dict()
    c, m, r = result["composite"], result["manifold"], result["reaching"]
    ce = c["counterexample"] or {}
    return {
        "method": "acvf_design.analysis.verify.verify",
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


def _verify(specs: Sequence[Mapping[str, Any]], results: Sequence[Mapping[str, Any]]) -> list[Any]:
    """The sampled Lyapunov check of each case (one compiled sampling kernel for the batch's path and law)."""
    out: list[Any] = []
    for spec in specs:
        try:
            out.append(_verify_one(spec))
        except AcvfError as exc:
            out.append(exc)
    return out


def _ocp_one(spec: Mapping[str, Any], metrics: Mapping[str, Any]) -> dict[str, Any]:
    from acvf_design.analysis.ocp import OcpProblem, solve_ocp

    o = spec["ocp"]
    settle_by = o["settle_by"]
    duration = spec["simulation"]["duration"]
    if settle_by == "law":
        settle_by = metrics.get("first_settling_time_s")
        if settle_by is None or not (0 < settle_by < duration):
            return {"status": "skipped: the law did not settle from the first start", "effort_best_found": None, "gap": None}
    problem = OcpProblem(spec["path"], float(settle_by), case_starts(spec)[0], model_of(spec), horizon=duration, intervals=o["intervals"])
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


def _ocp(specs: Sequence[Mapping[str, Any]], results: Sequence[Mapping[str, Any]]) -> list[Any]:
    """The OCP effort bound of each case (an infeasible problem is a result of the case, not a failure of it)."""
    out: list[Any] = []
    for spec, done in zip(specs, results, strict=True):
        try:
            out.append(_ocp_one(spec, done.get("metrics", {})))
        except AcvfError as exc:
            out.append({"status": f"{type(exc).__name__}: {' '.join(str(exc).split())}", "effort_best_found": None, "gap": None})
    return out


# ---- the fly compute: each case flown on a JSBSim airframe ----

#: Keys of the ``[fly]`` table.
FLY_KEYS = ("aircraft", "airspeed", "scale", "turbulence", "seed", "bank_limit_deg", "duration", "rate")
#: ``[fly]`` defaults (``airspeed``: the airframe's cruise speed; ``bank_limit_deg``: the case's, else this).
FLY_DEFAULTS: dict[str, Any] = {
    "aircraft": "J3Cub",
    "scale": "auto",
    "turbulence": "none",
    "seed": 0,
    "bank_limit_deg": 30.0,
    "duration": 60.0,
    "rate": 50.0,
}
#: Airspeed (m/s) of an aircraft folder the toolkit does not know (as ``acvf fly``).
OTHER_AIRSPEED = 25.0
#: RK4 steps of the batched kernel that cost about as much as one guidance step of a flight (the guidance,
#: the inner loop and JSBSim's steps), so that :func:`~acvf_design.sweep.run.make_batches` weighs a flight
#: against kernel work.
GUIDANCE_STEP_COST = 2_000
#: Metrics the kinematic run does not have.
SIXDOF_ONLY = ("altitude_excursion_m", "airspeed_excursion_mps", "peak_sideslip_deg")

# JSBSim prints its banner from C++ on file descriptor 1, which the 6-DoF layer silences by redirecting
# it; two flights in threads of one process (a threaded Dask worker) would race on that redirection.
_FLIGHT_LOCK = threading.Lock()


def default_airspeed(aircraft: str) -> float:
    """The cruise airspeed (m/s) of a bundled airframe, else :data:`OTHER_AIRSPEED`."""
    from acvf_design.sixdof.aircraft import BUNDLED

    return BUNDLED[aircraft].default_airspeed if aircraft in BUNDLED else OTHER_AIRSPEED


def case_options(options: Mapping[str, Any], airspeed: float, model: Mapping[str, Any]) -> dict[str, Any]:
    """The ``fly`` entry of a case spec: the ``[fly]`` options with the scale and bank limit resolved for the case.

    ``scale = "auto"`` becomes s = (V / airspeed)², ``"none"`` becomes 1; the bank limit is the ``[fly]``
    table's when it gives one, else the case's ``bank_limit_deg``, else 30°.
    """
    out = {key: options[key] for key in FLY_KEYS if key not in ("scale", "bank_limit_deg")}
    scale = options["scale"]
    out["scale"] = (options["airspeed"] / airspeed) ** 2 if scale == "auto" else 1.0 if scale == "none" else float(scale)
    bank = options.get("bank_limit_deg")
    if bank is None:
        bank = model.get("bank_limit_deg", FLY_DEFAULTS["bank_limit_deg"])
    out["bank_limit_deg"] = float(bank)
    return out


def flight_setup(spec: Mapping[str, Any]) -> Any:
    """The :class:`~acvf_design.sixdof.guided_flight.FlightSetup` of a case (raises ``ParameterError`` for one it refuses)."""
    from acvf_design.sixdof.guided_flight import FlightSetup

    f = spec["fly"]
    return FlightSetup(
        aircraft=f["aircraft"],
        airspeed=float(f["airspeed"]),
        wind_speed=float(spec["wind_speed"]),
        wind_direction=math.radians(float(spec["wind_direction_deg"])),
        duration=float(f["duration"]),
        bank_limit=math.radians(float(f["bank_limit_deg"])),
        turbulence=f["turbulence"],
        seed=int(f["seed"]),
        guidance_rate=float(f["rate"]),
    )


def flight_cost(spec: Mapping[str, Any]) -> int:
    """A case's flight in RK4-step equivalents (guidance steps × :data:`GUIDANCE_STEP_COST`), 0 without ``fly``."""
    if "fly" not in spec["compute"]:
        return 0
    f = spec["fly"]
    return max(1, math.ceil(float(f["duration"]) * float(f["rate"]))) * GUIDANCE_STEP_COST


def _metric_names() -> list[str]:
    from acvf_design.sixdof.outcome import RunMetrics

    return [f.name for f in dataclasses.fields(RunMetrics)]


def _entry(spec: Mapping[str, Any], status: str, result: Any = None) -> dict[str, Any]:
    f = spec["fly"]
    out: dict[str, Any] = {
        "status": status,
        "aircraft": f["aircraft"],
        "airspeed": float(f["airspeed"]),
        "scale": result.scale if result is not None else float(f["scale"]),
        "turbulence": f["turbulence"],
    }
    six = result.sixdof.to_dict() if result is not None else {}
    kin = result.kinematic.to_dict() if result is not None and result.kinematic is not None else {}
    for name in _metric_names():
        out[f"sixdof_{name}"] = six.get(name)
    for name in _metric_names():
        if name not in SIXDOF_ONLY:
            out[f"kinematic_{name}"] = kin.get(name)
    return out


def fly_case(spec: Mapping[str, Any], start: Sequence[float]) -> dict[str, Any]:
    """Fly one case on its ``[fly]`` airframe from ``start``; never raises for a flight the airframe cannot fly.

    Parameters
    ----------
    spec
        A case spec with its ``fly`` entry (the ``[fly]`` options resolved for the case).
    start
        ``(x, y, chi)``: m, m, rad, before scaling.

    Returns
    -------
    dict
        The flat ``fly`` entry of the case's result: ``status`` (``"flown"``, or the error that stopped
        the flight), the airframe, airspeed, scale and turbulence, and the ``sixdof_*`` and ``kinematic_*``
        metrics (``None`` when not flown).

    Examples
    --------
    A flight the setup refuses (here: far above the step limit) is the case's result, not an exception:

    >>> from acvf_design.sweep.config import parse_config, plan
    >>> spec = plan(parse_config('[sweep]\\ncompute = ["fly"]\\n[fly]\\naircraft = "J3Cub"\\n'))[0].spec
    >>> spec["fly"]["duration"] = 1e9
    >>> entry = fly_case(spec, (-100.0, -20.0, math.pi / 2))
    >>> entry["status"].split(":")[0], entry["aircraft"], entry["sixdof_settling_time_2m_s"]
    ('ParameterError', 'J3Cub', None)
    """
    from acvf_design.sixdof.guided_flight import fly

    scale = float(spec["fly"]["scale"])
    try:
        setup = flight_setup(spec)  # a refused setup (a flight above the step limit) is this case's result, like a failed flight
        with _FLIGHT_LOCK:
            result = fly(spec["path"], spec["law"], tuple(start), setup, dict(spec["params"]), scale=None if scale == 1.0 else scale)
    except AcvfError as exc:
        return _entry(spec, f"{type(exc).__name__}: {' '.join(str(exc).split())}")
    return _entry(spec, "flown", result)


def fly_cases(specs: Sequence[Mapping[str, Any]], starts: Sequence[Sequence[float]]) -> list[Any]:
    """Each case flown from its start (one entry per case; see :func:`fly_case`)."""
    return [fly_case(spec, start) for spec, start in zip(specs, starts, strict=True)]


def _fly(specs: Sequence[Mapping[str, Any]], results: Sequence[Mapping[str, Any]]) -> list[Any]:
    """Each case flown on the JSBSim airframe of ``[fly]`` from its first start."""
    return fly_cases(specs, [case_starts(spec)[0] for spec in specs])


#: The computes by name, in the order they run (see the module docstring to add one).
COMPUTES: dict[str, BatchCompute] = {"metrics": _metrics, "verify": _verify, "ocp": _ocp, "fly": _fly}
#: Computes that run on the compiled kernels, which thread over every core themselves.
KERNEL_COMPUTES = frozenset({"metrics", "verify"})


def kernel_only(spec: Mapping[str, Any]) -> bool:
    """Whether every compute of a case runs on the compiled kernels (``verify`` with ``method = "sample"``)."""
    if any(name not in KERNEL_COMPUTES for name in spec["compute"]):
        return False
    return "verify" not in spec["compute"] or spec["verify"].get("method", "sample") == "sample"


def _user_error(exc: BaseException) -> bool:
    """Whether a case's failure is deterministic and stored: a user error, but not a missing or failing C compiler (this machine's)."""
    from acvf_design.codegen.compiler import CompilerUnavailable

    return isinstance(exc, AcvfError) and not isinstance(exc, CompilerUnavailable)


def _one_line(exc: BaseException) -> str:
    return f"{type(exc).__name__}: {' '.join(str(exc).split())}"


def _run(name: str, specs: Sequence[Mapping[str, Any]], results: Sequence[Mapping[str, Any]]) -> list[Any]:
    """``COMPUTES[name]`` over the batch; if it fails as a whole, case by case (each failure that case's entry)."""
    fn = COMPUTES[name]
    try:
        out = fn(specs, results)
        if len(out) != len(specs):
            raise RuntimeError(f"compute {name!r} returned {len(out)} entries for {len(specs)} cases")
        return out
    except (KeyboardInterrupt, SystemExit):
        raise
    except Exception as exc:
        if len(specs) == 1:
            return [exc]
    out = []
    for spec, done in zip(specs, results, strict=True):
        try:
            out.extend(fn([spec], [done]))
        except (KeyboardInterrupt, SystemExit):
            raise
        except Exception as exc:
            out.append(exc)
    return out


def compute_batch(specs: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """Compute a batch of cases of one group; never raises. One outcome per spec, in order.

    Parameters
    ----------
    specs
        Case specs of one group (:func:`acvf_design.sweep.run.make_batches`): same path, law, model
        options, simulation and computes.

    Returns
    -------
    list of dict
        Each outcome is ``{"status": "ok", "result": ...}``, ``{"status": "error", "error": ...}`` for a
        user error (an :class:`~acvf_design.errors.AcvfError`: deterministic, stored, not retried) or
        ``{"status": "crash", ...}`` for anything else, a missing or failing C compiler included (not
        stored, retried by the next run); ``seconds`` is the batch's wall time shared evenly among its
        cases, ``worker`` the host and process that computed it.

    Examples
    --------
    >>> from acvf_design.sweep.config import parse_config, plan
    >>> cases = plan(parse_config("[parameters]\\nk = [0.08, 0.12]\\n[simulation]\\nduration = 1.0\\n"))
    >>> [outcome["status"] for outcome in compute_batch([case.spec for case in cases])]
    ['ok', 'ok']
    """
    started = time.perf_counter()
    worker = f"{socket.gethostname()}:{os.getpid()}"
    results: list[dict[str, Any]] = [{} for _ in specs]
    failed: list[BaseException | None] = [None] * len(specs)
    names = [n for n in COMPUTES if any(n in s["compute"] for s in specs)]
    for name in names:
        live = [i for i, s in enumerate(specs) if failed[i] is None and name in s["compute"]]
        if not live:
            continue
        out = _run(name, [specs[i] for i in live], [results[i] for i in live])
        for i, entry in zip(live, out, strict=True):
            if isinstance(entry, BaseException):
                failed[i] = entry
            else:
                results[i][name] = entry
    share = (time.perf_counter() - started) / max(1, len(specs))
    outcomes = []
    for i in range(len(specs)):
        exc = failed[i]
        if exc is None:
            status, error = "ok", None
        else:
            status, error = ("error" if _user_error(exc) else "crash"), _one_line(exc)
        outcomes.append(
            {
                "status": status,
                "error": error,
                "result": jsonable(_scalar_leaves(results[i])) if status == "ok" else None,
                "seconds": share,
                "worker": worker,
            }
        )
    return outcomes


def compute_case(spec: Mapping[str, Any]) -> dict[str, Any]:
    """One case on its own (a batch of one); never raises.

    Parameters
    ----------
    spec
        A case spec (:attr:`acvf_design.sweep.config.Case.spec`).

    Returns
    -------
    dict
        The case's outcome, as :func:`compute_batch` gives it.

    Examples
    --------
    >>> from acvf_design.sweep.config import parse_config, plan
    >>> spec = plan(parse_config("[parameters]\\nk = 0.12\\n[simulation]\\nduration = 5.0\\n"))[0].spec
    >>> outcome = compute_case(spec)
    >>> outcome["status"], outcome["result"]["metrics"]["starts"]
    ('ok', 1)
    """
    return compute_batch([spec])[0]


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


__all__ = ["COMPUTES", "FLY_DEFAULTS", "FLY_KEYS", "case_starts", "compute_batch", "compute_case", "fly_case", "model_of"]
