"""The ``fly`` compute of a sweep: each case flown on a JSBSim 6-DoF airframe, with the kinematic run beside it.

A case is flown by :func:`acvf_design.sixdof.fly.fly` from the first start of its initial-condition set,
in its wind, on the airframe and at the airspeed of the config's ``[fly]`` table. A sweep's cases are
designed at their own ``airspeed`` (10 m/s by default); ``scale = "auto"`` (the default) flies them at the
airframe's speed V by dynamic similarity, s = (V / airspeed)² (path, start and gains scaled by
:mod:`acvf_design.sixdof.scaling`); ``scale = "none"`` flies the path as written. The metrics of both runs
(settling to ±2 m and ±5 m, the error after settling and over the last third, the bank, and on the
airframe the altitude, airspeed and sideslip excursions) are stored flat, ``sixdof_*`` and ``kinematic_*``.

A flight that the airframe cannot fly (the trim fails, it loses its altitude, the guidance is undefined
where it flies) is a result of the case: its ``status`` names the error and its metrics are ``None``.
Each flight is a JSBSim run of about a second, so batches of ``fly`` cases are spread over processes or
Dask workers (:mod:`acvf_design.sweep.batches` counts a flight's cost as :data:`GUIDANCE_STEP_COST` RK4
steps per guidance step).
"""

from __future__ import annotations

import dataclasses
import math
import threading
from collections.abc import Mapping, Sequence
from typing import Any

from acvf_design.errors import AcvfError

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
#: RK4 steps of the batched kernel that cost about as much as one guidance step of a flight (one core:
#: a JSBSim flight runs some 2,500–3,000 guidance steps a second, the kernel 5–8e6 RK4 steps).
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
    """The :class:`~acvf_design.sixdof.fly.FlightSetup` of a case (raises ``ParameterError`` for one it refuses)."""
    from acvf_design.sixdof.fly import FlightSetup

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
    from acvf_design.sixdof.metrics import RunMetrics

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
    """Fly one case from ``start = (x, y, chi)`` (m, m, rad, before scaling); the flat ``fly`` entry of its result."""
    from acvf_design.sixdof.fly import fly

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


__all__ = [
    "FLY_DEFAULTS",
    "FLY_KEYS",
    "GUIDANCE_STEP_COST",
    "case_options",
    "default_airspeed",
    "flight_cost",
    "flight_setup",
    "fly_case",
    "fly_cases",
]
