"""Reading and checking a sweep configuration: TOML text or nested dicts into a :class:`SweepConfig`.

Every error is one :class:`~acvf_design.errors.ConfigError` line naming the key and its line; the
check ends by planning the design (:func:`acvf_design.sweep.plan.plan`), so an empty or unflyable
design fails at load time.
"""

from __future__ import annotations

import copy
import math
import os
import sys
from collections.abc import Mapping, Sequence
from functools import lru_cache
from pathlib import Path
from typing import Any

from acvf_design.errors import AcvfError, ConfigError, ParameterError
from acvf_design.sweep.compute import COMPUTES
from acvf_design.sweep.fly import FLY_DEFAULTS, FLY_KEYS, default_airspeed
from acvf_design.sweep.plan import check_max_cases, check_size, plan
from acvf_design.sweep.schema import (
    BUILTIN_INITIAL_CONDITIONS,
    CASE_DEFAULTS,
    CASE_PARAMETERS,
    EXAMPLE_CONFIG,
    MAX_CASES,
    MAX_STARTS,
    KeyLines,
    SweepConfig,
)

#: The computes a config may name (the registry's, in the order they run).
COMPUTE_CHOICES = tuple(COMPUTES)
#: ``[verify] method``: the sampled V̇ on the compiled kernel, or the complete verification of each case.
VERIFY_METHODS = ("sample", "full")

_TOP_LEVEL = {
    "sweep": ("design", "cases", "seed", "compute", "name", "max_cases", "max_starts"),
    "parameters": None,  # checked against the parameter names
    "initial_conditions": None,  # one table per named set
    "simulation": ("duration", "dt"),
    "verify": ("method", "samples", "x", "e", "chi_deg", "refine", "certify", "e_min", "seed", "worst"),
    "ocp": ("settle_by", "intervals", "perturbations"),
    "fly": FLY_KEYS,
}
_IC_KEYS = ("starts", "random", "x", "e", "chi_deg", "seed")


def _law_parameter_names() -> dict[str, list[str]]:
    """Every registered law's parameter names."""
    from acvf_design.laws import get_law, law_names

    return {name: [p.name for p in get_law(name).params] for name in law_names()}


def load_config(path: str | os.PathLike[str], max_cases: int | None = None) -> SweepConfig:
    """Read and check a TOML sweep configuration.

    Raises
    ------
    ConfigError
        For unreadable or malformed TOML (with tomllib's line and column), an unknown key (with its
        line), a bad value, or an empty design.
    """
    source = Path(path)
    try:
        text = source.read_text(encoding="utf-8")
    except OSError as exc:
        raise ConfigError(f"cannot read sweep config {source}: {exc.strerror or exc}") from None
    except UnicodeDecodeError:
        raise ConfigError(f"sweep config {source} is not UTF-8 text") from None
    return parse_config(text, str(source), max_cases=max_cases)


def parse_config(text: str, source: str = "<config>", max_cases: int | None = None) -> SweepConfig:
    """Parse TOML ``text`` into a checked :class:`SweepConfig` (see :func:`load_config`; ``max_cases`` overrides the config's)."""
    if sys.version_info >= (3, 11):
        import tomllib
    else:  # pragma: no cover
        import tomli as tomllib
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{source}: malformed TOML: {' '.join(str(exc).split())}") from None
    return config_from_dict(data, source, KeyLines(text), max_cases=max_cases)


def config_from_dict(
    data: Mapping[str, Any], source: str = "<config>", lines: KeyLines | None = None, max_cases: int | None = None
) -> SweepConfig:
    """Check a configuration given as nested dicts (the parsed TOML) and return a :class:`SweepConfig`.

    The design's size is checked against ``max_cases`` (default ``[sweep] max_cases``, else
    :data:`~acvf_design.sweep.schema.MAX_CASES`) before anything is expanded.
    """
    cfg = SweepConfig(source=source, lines=lines or KeyLines(None))
    data = copy.deepcopy(dict(data))
    for table, value in data.items():
        if table not in _TOP_LEVEL:
            raise cfg.fail([table], f"unknown table or key {table!r}; known: {', '.join(_TOP_LEVEL)}")
        if not isinstance(value, dict):
            raise cfg.fail([table], f"{table!r} must be a table")
        allowed = _TOP_LEVEL[table]
        if allowed is not None:
            for key in value:
                if key not in allowed:
                    raise cfg.fail([table, key], f"unknown key {key!r} in [{table}]; known: {', '.join(allowed)}")
    sweep = data.get("sweep", {})
    cfg.design = _choice(cfg, ["sweep", "design"], sweep.get("design", "grid"), ("grid", "random"))
    cfg.name = str(sweep.get("name", "sweep"))
    cfg.seed = _integer(cfg, ["sweep", "seed"], sweep.get("seed", 0), minimum=0)
    cfg.max_cases = _integer(cfg, ["sweep", "max_cases"], sweep.get("max_cases", MAX_CASES), minimum=1)
    if max_cases is not None:
        cfg.max_cases = _integer(cfg, ["--max-cases"], max_cases, minimum=1)
        check_max_cases(cfg, ["--max-cases"])
    elif "max_cases" in sweep:
        check_max_cases(cfg)  # before any axis is expanded
    cfg.max_starts = _integer(cfg, ["sweep", "max_starts"], sweep.get("max_starts", MAX_STARTS), minimum=1)
    compute = sweep.get("compute", ["metrics"])
    compute = [compute] if isinstance(compute, str) else compute
    if not isinstance(compute, list) or not compute:
        raise cfg.fail(["sweep", "compute"], f"compute must be a non-empty list of {', '.join(COMPUTE_CHOICES)}")
    for item in compute:
        _choice(cfg, ["sweep", "compute"], item, COMPUTE_CHOICES)
    cfg.compute = tuple(sorted(set(compute), key=COMPUTE_CHOICES.index))
    if "ocp" in cfg.compute and "metrics" not in cfg.compute:
        cfg.compute = tuple(sorted(set(cfg.compute) | {"metrics"}, key=COMPUTE_CHOICES.index))
    if cfg.design == "random":
        if "cases" not in sweep:
            raise cfg.fail(["sweep"], "a random design needs `cases` (the number of draws)")
        cfg.cases = _integer(cfg, ["sweep", "cases"], sweep["cases"], minimum=0)
        if cfg.cases == 0:
            raise cfg.fail(["sweep", "cases"], "empty design: cases = 0")
    elif "cases" in sweep:
        raise cfg.fail(["sweep", "cases"], "`cases` applies to design = 'random' only")

    law_params = _law_parameter_names()
    known = set(CASE_PARAMETERS) | {p for names in law_params.values() for p in names}
    parameters = data.get("parameters", {})
    for name, value in parameters.items():
        if name not in known:
            raise cfg.fail(["parameters", name], f"unknown parameter {name!r}; known: {', '.join(sorted(known))}")
        cfg.parameters[name] = _axis(cfg, name, value)

    ic_tables = data.get("initial_conditions", {})
    for name, spec in ic_tables.items():
        cfg.initial_conditions[name] = _initial_conditions(cfg, name, spec)
    for name in _values_of(cfg.parameters.get("initial_conditions", [CASE_DEFAULTS["initial_conditions"]])):
        if not isinstance(name, str):
            raise cfg.fail(["parameters", "initial_conditions"], f"initial_conditions names a set by its name, got {name!r}")
        if name not in cfg.initial_conditions:
            if name in BUILTIN_INITIAL_CONDITIONS:
                cfg.initial_conditions[name] = copy.deepcopy(BUILTIN_INITIAL_CONDITIONS[name])
            else:
                known_sets = ", ".join(sorted(set(cfg.initial_conditions) | set(BUILTIN_INITIAL_CONDITIONS)))
                raise cfg.fail(
                    ["parameters", "initial_conditions"],
                    f"no initial-condition set {name!r}; define [initial_conditions.{name}] (known: {known_sets})",
                )

    sim = data.get("simulation", {})
    cfg.simulation = {
        "duration": _positive(cfg, ["simulation", "duration"], sim.get("duration", 15.0)),
        "dt": _positive(cfg, ["simulation", "dt"], sim.get("dt", 1e-3)),
    }
    if cfg.simulation["dt"] > cfg.simulation["duration"]:
        raise cfg.fail(["simulation", "dt"], "the step is longer than the duration")

    ver = data.get("verify", {})
    method = _choice(cfg, ["verify", "method"], ver.get("method", "sample"), VERIFY_METHODS)
    for option in ("refine", "certify", "e_min", "worst"):
        if option in ver and method != "full":
            raise cfg.fail(["verify", option], f"{option} applies to method = 'full' (the complete verification of each case) only")
    cfg.verify = {
        "method": method,
        "samples": _integer(cfg, ["verify", "samples"], ver.get("samples", 4096), minimum=1),
        "x": _range(cfg, ["verify", "x"], ver.get("x", [-150.0, 150.0])),
        "e": _range(cfg, ["verify", "e"], ver.get("e", [-40.0, 40.0])),
        "chi_deg": _range(cfg, ["verify", "chi_deg"], ver.get("chi_deg", [-180.0, 180.0])),
        "refine": _boolean(cfg, ["verify", "refine"], ver.get("refine", False)),
        "certify": _boolean(cfg, ["verify", "certify"], ver.get("certify", False)),
        "e_min": _positive(cfg, ["verify", "e_min"], ver.get("e_min", 0.01)),
        "seed": _integer(cfg, ["verify", "seed"], ver.get("seed", 0), minimum=0),
        "worst": _integer(cfg, ["verify", "worst"], ver.get("worst", 3), minimum=1),
    }
    if cfg.verify["chi_deg"][1] - cfg.verify["chi_deg"][0] > 360.0 + 1e-9:
        raise cfg.fail(["verify", "chi_deg"], "chi_deg spans more than 360 degrees")

    ocp = data.get("ocp", {})
    settle_by = ocp.get("settle_by", "law")
    if settle_by != "law":
        settle_by = _positive(cfg, ["ocp", "settle_by"], settle_by)
    cfg.ocp = {
        "settle_by": settle_by,
        "intervals": _integer(cfg, ["ocp", "intervals"], ocp.get("intervals", 750), minimum=2),
        "perturbations": _integer(cfg, ["ocp", "perturbations"], ocp.get("perturbations", 0), minimum=0),
    }
    _check_intervals(cfg, cfg.ocp["intervals"])
    if "ocp" in cfg.compute:
        try:
            import importlib

            importlib.import_module("acvf_design.analysis.ocp")
        except ImportError:
            raise cfg.fail(["sweep", "compute"], "compute = 'ocp' needs acvf_design.analysis.ocp, which is not available") from None
    cfg.fly = _fly_options(cfg, data.get("fly", {}))
    check_size(cfg)
    plan(cfg)  # an empty or inconsistent design fails here, naming the key
    return cfg


def _fly_options(cfg: SweepConfig, table: Mapping[str, Any]) -> dict[str, Any]:
    """The checked ``[fly]`` table ({} when the config neither computes ``fly`` nor gives the table)."""
    if "fly" not in cfg.compute and not table:
        return {}
    from acvf_design.sixdof.aircraft import resolve_aircraft
    from acvf_design.sixdof.fly import TURBULENCE, FlightSetup

    aircraft = table.get("aircraft", FLY_DEFAULTS["aircraft"])
    if not isinstance(aircraft, str) or not aircraft.strip():
        raise cfg.fail(["fly", "aircraft"], f"an aircraft is a name such as 'J3Cub' or the path of an aircraft folder, got {aircraft!r}")
    try:
        name, parent = resolve_aircraft(aircraft)
    except AcvfError as exc:
        raise cfg.fail(["fly", "aircraft"], " ".join(str(exc).split())) from None
    if parent is not None:  # a user's aircraft folder, by its absolute path (workers may run elsewhere)
        aircraft = os.path.join(parent, name)
    scale = table.get("scale", FLY_DEFAULTS["scale"])
    if scale not in ("auto", "none"):
        if isinstance(scale, str):
            raise cfg.fail(["fly", "scale"], f"must be 'auto', 'none' or a positive number, got {scale!r}")
        scale = _positive(cfg, ["fly", "scale"], scale)
    bank = table.get("bank_limit_deg")
    if bank is not None:
        bank = _positive(cfg, ["fly", "bank_limit_deg"], bank)
        if bank >= 90.0:
            raise cfg.fail(["fly", "bank_limit_deg"], f"must be below 90 degrees, got {bank:g}")
    options = {
        "aircraft": aircraft,
        "airspeed": _positive(cfg, ["fly", "airspeed"], table.get("airspeed", default_airspeed(aircraft))),
        "scale": scale,
        "turbulence": _choice(cfg, ["fly", "turbulence"], table.get("turbulence", FLY_DEFAULTS["turbulence"]), tuple(TURBULENCE)),
        "seed": _integer(cfg, ["fly", "seed"], table.get("seed", FLY_DEFAULTS["seed"]), minimum=0),
        "bank_limit_deg": bank,
        "duration": _positive(cfg, ["fly", "duration"], table.get("duration", FLY_DEFAULTS["duration"])),
        "rate": _positive(cfg, ["fly", "rate"], table.get("rate", FLY_DEFAULTS["rate"])),
    }
    try:  # what the flight itself refuses (e.g. a guidance rate JSBSim's 100 Hz is not a whole multiple of)
        FlightSetup(airspeed=options["airspeed"], wind_speed=0.0, duration=options["duration"], guidance_rate=options["rate"])
    except AcvfError as exc:
        message = " ".join(str(exc).split()).replace("--max-steps N or ", "")  # acvf sweep has no --max-steps
        key = "duration" if message.startswith(("a flight of", "duration")) else "rate"
        raise cfg.fail(["fly", key], message) from None
    return options


def _check_intervals(cfg: SweepConfig, intervals: int) -> None:
    """``[ocp] intervals`` against the OCP's limit (:func:`~acvf_design.analysis.ocp.problem.check_intervals`), as a config error."""
    from acvf_design.analysis.ocp.problem import check_intervals

    try:
        check_intervals(intervals, option="[ocp] intervals")
    except ParameterError as exc:
        raise cfg.fail(["ocp", "intervals"], " ".join(str(exc).split())) from None


@lru_cache(maxsize=256)
def _path_problem(text: str) -> str | None:
    """Why ``text`` is not a path (one line), or None; each distinct text is parsed once per process."""
    from acvf_design.paths import parse_path

    try:
        parse_path(text)
    except AcvfError as exc:
        return " ".join(str(exc).split())
    return None


def _values_of(axis: Any) -> list[Any]:
    return axis if isinstance(axis, list) else []


def _choice(cfg: SweepConfig, key: list[str], value: Any, choices: Sequence[str]) -> str:
    if value not in choices:
        raise cfg.fail(key, f"must be one of {', '.join(repr(c) for c in choices)}, got {value!r}")
    return str(value)


def _number(cfg: SweepConfig, key: list[str], value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise cfg.fail(key, f"must be a finite number, got {value!r}")
    return float(value)


def _positive(cfg: SweepConfig, key: list[str], value: Any) -> float:
    number = _number(cfg, key, value)
    if number <= 0:
        raise cfg.fail(key, f"must be positive, got {number:g}")
    return number


def _integer(cfg: SweepConfig, key: list[str], value: Any, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise cfg.fail(key, f"must be a whole number, got {value!r}")
    if value < minimum:
        raise cfg.fail(key, f"must be at least {minimum}, got {value}")
    return int(value)


def _boolean(cfg: SweepConfig, key: list[str], value: Any) -> bool:
    if not isinstance(value, bool):
        raise cfg.fail(key, f"must be true or false, got {value!r}")
    return value


def _range(cfg: SweepConfig, key: list[str], value: Any) -> list[float]:
    if not isinstance(value, list) or len(value) != 2:
        raise cfg.fail(key, f"must be [low, high], got {value!r}")
    lo, hi = (_number(cfg, key, v) for v in value)
    if hi <= lo:
        raise cfg.fail(key, f"[{lo:g}, {hi:g}] has {'zero width' if hi == lo else 'high below low'}")
    return [lo, hi]


def _axis(cfg: SweepConfig, name: str, value: Any) -> Any:
    """A parameter's values: a list (grid axis / random choice) or ``{"min", "max"}`` (random uniform)."""
    key = ["parameters", name]
    textual = name in ("path", "law", "initial_conditions")
    if isinstance(value, dict):
        if textual:
            raise cfg.fail(key, f"{name} takes a value or a list of values, not a table")
        if set(value) == {"start", "stop", "num"}:
            num = _integer(cfg, key + ["num"], value["num"], minimum=0)
            if num == 0:
                raise cfg.fail(key + ["num"], f"empty design: {name} has num = 0")
            if num > cfg.max_cases:
                raise cfg.fail(
                    key + ["num"], f"{name} has num = {num:,}, above the limit of {cfg.max_cases:,} cases (raise [sweep] max_cases)"
                )
            lo, hi = _number(cfg, key + ["start"], value["start"]), _number(cfg, key + ["stop"], value["stop"])
            values = [lo + (hi - lo) * i / (num - 1) for i in range(num)] if num > 1 else [lo]
            return [_check_value(cfg, name, v) for v in values]
        if set(value) == {"min", "max"}:
            if cfg.design != "random":
                raise cfg.fail(key, f"{name} = {{min, max}} needs design = 'random'; a grid takes a list or {{start, stop, num}}")
            lo, hi = _check_value(cfg, name, value["min"]), _check_value(cfg, name, value["max"])
            if hi < lo:
                raise cfg.fail(key, f"{name}: max {hi:g} is below min {lo:g}")
            return {"min": lo, "max": hi}
        raise cfg.fail(key, f"{name} as a table needs {{start, stop, num}} (grid) or {{min, max}} (random), got keys {sorted(value)}")
    values = value if isinstance(value, list) else [value]
    if not values:
        raise cfg.fail(key, f"empty design: {name} is an empty list")
    if len(values) > cfg.max_cases:
        raise cfg.fail(key, f"{name} has {len(values):,} values, above the limit of {cfg.max_cases:,} cases (raise [sweep] max_cases)")
    return [_check_value(cfg, name, v) for v in values]


def _check_value(cfg: SweepConfig, name: str, value: Any) -> Any:
    key = ["parameters", name]
    if name == "path":
        if not isinstance(value, str):
            raise cfg.fail(key, f'a path is text such as "10*sin(0.05*x)", got {value!r}')
        problem = _path_problem(value)
        if problem:
            raise cfg.fail(key, f"path {value!r}: {problem}")
        return value
    if name == "law":
        from acvf_design.laws import law_names

        if value not in law_names():
            raise cfg.fail(key, f"unknown law {value!r}; known laws: {', '.join(law_names())}")
        return value
    if name == "initial_conditions":
        return value
    number = _number(cfg, key, value)
    if name in ("wind_speed",):
        if number < 0:
            raise cfg.fail(key, f"wind speed must be non-negative, got {number:g}")
    elif name == "roll_tau_s":
        if number < 0:
            raise cfg.fail(key, f"the roll time constant must be non-negative, got {number:g} s")
    elif name == "bank_limit_deg":
        if not 0 < number < 90:
            raise cfg.fail(key, f"the bank limit must be between 0 and 90 degrees, got {number:g}")
    elif name == "wind_direction_deg":
        pass
    elif number <= 0:
        raise cfg.fail(key, f"{name} must be positive, got {number:g}")
    return number


def _initial_conditions(cfg: SweepConfig, name: str, spec: Any) -> dict[str, Any]:
    key = ["initial_conditions", name]
    if not isinstance(spec, dict):
        raise cfg.fail(key, "an initial-condition set is a table with `starts` or `random`")
    for item in spec:
        if item not in _IC_KEYS:
            raise cfg.fail(key + [item], f"unknown key {item!r} in [initial_conditions.{name}]; known: {', '.join(_IC_KEYS)}")
    if "starts" in spec:
        if set(spec) - {"starts"}:
            raise cfg.fail(key, "give either `starts` or `random` (with x, e, chi_deg, seed), not both")
        starts = spec["starts"]
        if not isinstance(starts, list) or not starts:
            raise cfg.fail(key + ["starts"], "empty design: starts must be a non-empty list of [x, y, chi_deg]")
        out = []
        for start in starts:
            if not isinstance(start, list) or len(start) != 3:
                raise cfg.fail(key + ["starts"], f"each start is [x, y, chi_deg], got {start!r}")
            out.append([_number(cfg, key + ["starts"], v) for v in start])
        return {"starts": out}
    if "random" not in spec:
        raise cfg.fail(key, "an initial-condition set needs `starts` = [[x, y, chi_deg], ...] or `random` = N")
    n = _integer(cfg, key + ["random"], spec["random"], minimum=0)
    if n == 0:
        raise cfg.fail(key + ["random"], "empty design: random = 0 starts")
    if n > cfg.max_starts:
        raise cfg.fail(key + ["random"], f"{n:,} starts per case is above the limit of {cfg.max_starts:,} (raise [sweep] max_starts)")
    return {
        "random": n,
        "x": _range(cfg, key + ["x"], spec.get("x", [-100.0, 100.0])),
        "e": _range(cfg, key + ["e"], spec.get("e", [-40.0, 40.0])),
        "chi_deg": _range(cfg, key + ["chi_deg"], spec.get("chi_deg", [-180.0, 180.0])),
        "seed": _integer(cfg, key + ["seed"], spec.get("seed", 0), minimum=0),
    }


__all__ = ["EXAMPLE_CONFIG", "SweepConfig", "config_from_dict", "load_config", "parse_config"]
