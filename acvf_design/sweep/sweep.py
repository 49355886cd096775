"""Parameter sweeps: plan → run → store, resumable, process-parallel or on a Dask cluster.

A TOML configuration names a **design** (a grid, or random draws) over gains (k, η, ε, μ, α), airspeed,
wind speed and direction, paths, laws and initial-condition sets, and **what to compute** per case
(``metrics`` of closed-loop runs, ``verify`` of the Lyapunov claims, the ``ocp`` effort bound).

- **Plan** (:func:`plan`): the design expands into :class:`Case` objects, each keyed by the SHA-256
  of its canonical parameters (what is computed and how, never labels), duplicates merged.
- **Run** (:func:`run_sweep`): only the cases whose key is not in the store are submitted — to a
  local ``ProcessPoolExecutor`` (2 workers by default), to a ``dask.distributed`` scheduler
  (``scheduler="tcp://host:port"``), or in this process (``workers=0``).
- **Store** (:class:`SweepStore`): SQLite in WAL mode; each finished case is written in its own
  transaction, by the coordinating process only. ``kill -9`` at any moment loses at most the cases in
  flight; the store is never half-written, and a rerun computes exactly the missing cases.

Exports to CSV and Parquet flatten parameters and results into one row per case.
"""

from __future__ import annotations

import copy
import csv
import hashlib
import io
import itertools
import json
import math
import os
import re
import socket
import sqlite3
import sys
import time
import uuid
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Any

from acvf_design.errors import AcvfError, ConfigError, ParameterError
from acvf_design.version import __version__

#: Bumped when the meaning of a case's spec or result changes (old rows then no longer match).
SCHEMA = 1
#: What a case can compute.
COMPUTE_CHOICES = ("metrics", "verify", "ocp")
#: Parameters of a case besides the laws' own gains.
CASE_PARAMETERS = ("path", "law", "mu", "airspeed", "wind_speed", "wind_direction_deg", "initial_conditions")
#: Defaults of the case parameters (the paper's scenario).
CASE_DEFAULTS: dict[str, Any] = {
    "path": "10*sin(0.05*x)",
    "law": "proposed",
    "mu": 1.0,
    "airspeed": 10.0,
    "wind_speed": 5.0,
    "wind_direction_deg": 30.0,
    "initial_conditions": "table1",
}
#: The built-in initial-condition set: the paper's Table I start.
BUILTIN_INITIAL_CONDITIONS: dict[str, dict[str, Any]] = {"table1": {"starts": [[-100.0, -20.0, 90.0]]}}
#: Up to this many starts are flown one by one with the scalar simulator; more go through the batched one.
SCALAR_STARTS = 12

_TOP_LEVEL = {
    "sweep": ("design", "cases", "seed", "compute", "name"),
    "parameters": None,  # checked against the parameter names
    "initial_conditions": None,  # one table per named set
    "simulation": ("duration", "dt"),
    "verify": ("samples", "x", "e", "chi_deg", "refine", "certify", "e_min", "seed", "worst"),
    "ocp": ("settle_by", "intervals", "perturbations"),
}
_IC_KEYS = ("starts", "random", "x", "e", "chi_deg", "seed")

EXAMPLE_CONFIG = """\
# acvf sweep example: 216 cases (3 k x 3 eta x 3 wind speeds x 4 wind directions x 2 paths),
# closed-loop metrics from the Table I start plus a 4096-sample Lyapunov check per case.
# Run:    acvf sweep example.toml --store example.sqlite
# Resume: run the same command again (only missing cases are computed).
# Export: acvf sweep example.toml --store example.sqlite --export example.parquet

[sweep]
name = "example"
design = "grid"            # "grid": every combination; "random": `cases` draws (lists: choice, {min, max}: uniform)
compute = ["metrics", "verify"]   # any of "metrics", "verify", "ocp"

[parameters]
path = ["10*sin(0.05*x)", "0.008*x**2"]
law = "proposed"
k = [0.06, 0.12, 0.24]
eta = [0.5, 1.0, 2.0]
eps = 1.0
mu = 1.0
airspeed = 10.0
wind_speed = [0.0, 2.5, 5.0]
wind_direction_deg = {start = 0.0, stop = 270.0, num = 4}
initial_conditions = "table1"

[initial_conditions.table1]
starts = [[-100.0, -20.0, 90.0]]   # x (m), y (m), course (deg)

[simulation]
duration = 20.0
dt = 0.001

[verify]
samples = 4096
x = [-150.0, 150.0]
e = [-40.0, 40.0]
chi_deg = [-180.0, 180.0]
refine = false
certify = false
"""


# ---------------------------------------------------------------------------------------------------
# Configuration
# ---------------------------------------------------------------------------------------------------


class _Lines:
    """Line numbers of the keys of a TOML text (tables, dotted keys, keys inside tables)."""

    _HEADER = re.compile(r"^\[\[?\s*([^\]]+?)\s*\]\]?$")
    _KEY = re.compile(r'^((?:"[^"]*"|[A-Za-z0-9_\-]+)(?:\s*\.\s*(?:"[^"]*"|[A-Za-z0-9_\-]+))*)\s*=')

    def __init__(self, text: str | None) -> None:
        self.lines: dict[tuple[str, ...], int] = {}
        table: tuple[str, ...] = ()
        for number, raw in enumerate((text or "").splitlines(), start=1):
            line = raw.strip()
            header = self._HEADER.match(line)
            if header:
                table = self._split(header.group(1))
                self.lines.setdefault(table, number)
                continue
            key = self._KEY.match(line)
            if key:
                self.lines.setdefault(table + self._split(key.group(1)), number)

    @staticmethod
    def _split(dotted: str) -> tuple[str, ...]:
        return tuple(part.strip().strip('"') for part in re.findall(r'"[^"]*"|[^.]+', dotted))

    def line(self, key: Sequence[str]) -> int | None:
        """The line of ``key`` or, failing that, of its nearest enclosing table or key."""
        key = tuple(key)
        while key:
            if key in self.lines:
                return self.lines[key]
            key = key[:-1]
        return None


@dataclass
class SweepConfig:
    """A parsed and checked sweep configuration (see :data:`EXAMPLE_CONFIG`).

    Attributes
    ----------
    design
        ``"grid"`` or ``"random"``.
    parameters
        Parameter name → list of values (grid axis or random choice) or ``{"min", "max"}`` (random uniform).
    initial_conditions
        Set name → ``{"starts": [[x, y, chi_deg], ...]}`` or ``{"random": n, "x", "e", "chi_deg", "seed"}``.
    compute
        Which of ``metrics``, ``verify``, ``ocp`` each case computes.
    """

    design: str = "grid"
    cases: int | None = None
    seed: int = 0
    name: str = "sweep"
    compute: tuple[str, ...] = ("metrics",)
    parameters: dict[str, Any] = field(default_factory=dict)
    initial_conditions: dict[str, dict[str, Any]] = field(default_factory=dict)
    simulation: dict[str, float] = field(default_factory=lambda: {"duration": 15.0, "dt": 1e-3})
    verify: dict[str, Any] = field(default_factory=dict)
    ocp: dict[str, Any] = field(default_factory=dict)
    source: str = "<config>"
    lines: _Lines = field(default_factory=lambda: _Lines(None), repr=False)

    def where(self, *key: str) -> str:
        """``"<source>: a.b (line N)"`` for error messages."""
        line = self.lines.line(key)
        return f"{self.source}: {'.'.join(key)}" + (f" (line {line})" if line else "")

    def fail(self, key: Sequence[str], message: str) -> ConfigError:
        """A one-line :class:`ConfigError` naming ``key`` and its line."""
        return ConfigError(f"{self.where(*key)}: {message}")

    def canonical(self) -> dict[str, Any]:
        """The configuration as plain data (for hashing and the run log)."""
        return {
            "design": self.design,
            "cases": self.cases,
            "seed": self.seed,
            "compute": list(self.compute),
            "parameters": self.parameters,
            "initial_conditions": self.initial_conditions,
            "simulation": self.simulation,
            "verify": self.verify,
            "ocp": self.ocp,
        }

    def digest(self) -> str:
        """SHA-256 of :meth:`canonical`."""
        return _digest(self.canonical())


def _digest(data: Any) -> str:
    return hashlib.sha256(json.dumps(data, sort_keys=True, separators=(",", ":"), allow_nan=False).encode("utf-8")).hexdigest()


def _law_parameter_names() -> dict[str, list[str]]:
    """Every registered law's parameter names."""
    from acvf_design.laws import get_law, law_names

    return {name: [p.name for p in get_law(name).params] for name in law_names()}


def load_config(path: str | os.PathLike[str]) -> SweepConfig:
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
    return parse_config(text, str(source))


def parse_config(text: str, source: str = "<config>") -> SweepConfig:
    """Parse TOML ``text`` into a checked :class:`SweepConfig` (see :func:`load_config`)."""
    if sys.version_info >= (3, 11):
        import tomllib
    else:  # pragma: no cover
        import tomli as tomllib
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{source}: malformed TOML: {' '.join(str(exc).split())}") from None
    return config_from_dict(data, source, _Lines(text))


def config_from_dict(data: Mapping[str, Any], source: str = "<config>", lines: _Lines | None = None) -> SweepConfig:
    """Check a configuration given as nested dicts (the parsed TOML) and return a :class:`SweepConfig`."""
    cfg = SweepConfig(source=source, lines=lines or _Lines(None))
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
                raise cfg.fail(
                    ["parameters", "initial_conditions"],
                    f"no initial-condition set {name!r}; define [initial_conditions.{name}] (known: {', '.join(sorted(set(cfg.initial_conditions) | set(BUILTIN_INITIAL_CONDITIONS)))})",
                )

    sim = data.get("simulation", {})
    cfg.simulation = {
        "duration": _positive(cfg, ["simulation", "duration"], sim.get("duration", 15.0)),
        "dt": _positive(cfg, ["simulation", "dt"], sim.get("dt", 1e-3)),
    }
    if cfg.simulation["dt"] > cfg.simulation["duration"]:
        raise cfg.fail(["simulation", "dt"], "the step is longer than the duration")

    ver = data.get("verify", {})
    cfg.verify = {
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
    if "ocp" in cfg.compute:
        try:
            import importlib

            importlib.import_module("acvf_design.analysis.ocp")
        except ImportError:
            raise cfg.fail(["sweep", "compute"], "compute = 'ocp' needs acvf_design.analysis.ocp, which is not available") from None
    plan(cfg)  # an empty or inconsistent design fails here, naming the key
    return cfg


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
    return [_check_value(cfg, name, v) for v in values]


def _check_value(cfg: SweepConfig, name: str, value: Any) -> Any:
    key = ["parameters", name]
    if name == "path":
        if not isinstance(value, str):
            raise cfg.fail(key, f'a path is text such as "10*sin(0.05*x)", got {value!r}')
        from acvf_design.paths.language import parse_path

        try:
            parse_path(value)
        except AcvfError as exc:
            raise cfg.fail(key, f"path {value!r}: {' '.join(str(exc).split())}") from None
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
    return {
        "random": n,
        "x": _range(cfg, key + ["x"], spec.get("x", [-100.0, 100.0])),
        "e": _range(cfg, key + ["e"], spec.get("e", [-40.0, 40.0])),
        "chi_deg": _range(cfg, key + ["chi_deg"], spec.get("chi_deg", [-180.0, 180.0])),
        "seed": _integer(cfg, key + ["seed"], spec.get("seed", 0), minimum=0),
    }


# ---------------------------------------------------------------------------------------------------
# Plan
# ---------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Case:
    """One case of a sweep.

    Attributes
    ----------
    key
        SHA-256 (hex, 32 characters) of ``spec``: the case's identity in the store.
    spec
        Everything that determines the result: path, law, gains, wind, starts, what to compute and how.
    label
        Names that do not change the result (the initial-condition set's name).
    """

    key: str
    spec: dict[str, Any]
    label: dict[str, Any]


def case_key(spec: Mapping[str, Any]) -> str:
    """The key of a case spec: SHA-256 of its canonical JSON, 32 hex characters."""
    return _digest(spec)[:32]


def _draws(cfg: SweepConfig) -> Iterable[dict[str, Any]]:
    names = sorted(cfg.parameters)
    if cfg.design == "grid":
        axes = [cfg.parameters[n] for n in names]
        for combo in itertools.product(*axes):
            yield dict(zip(names, combo, strict=True))
        return
    import numpy as np

    rng = np.random.default_rng(cfg.seed)
    for _ in range(int(cfg.cases or 0)):
        draw = {}
        for n in names:
            axis = cfg.parameters[n]
            if isinstance(axis, dict):
                draw[n] = float(rng.uniform(axis["min"], axis["max"]))
            else:
                draw[n] = axis[int(rng.integers(len(axis)))]
        yield draw


def plan(cfg: SweepConfig) -> list[Case]:
    """Expand the design into cases (duplicates — e.g. a gain the law does not take — merged).

    Raises
    ------
    ConfigError
        For an empty design or a case that cannot be flown (wind at or above airspeed, a law without
        the manifold that ``verify`` needs), naming the key.
    """
    from acvf_design.laws import SlidingModeLaw, get_law

    cases: dict[str, Case] = {}
    law_cache: dict[str, Any] = {}
    for draw in _draws(cfg):
        values = {**CASE_DEFAULTS, **draw}
        law_name = values["law"]
        law = law_cache.setdefault(law_name, get_law(law_name))
        if "verify" in cfg.compute and not isinstance(law, SlidingModeLaw):
            raise cfg.fail(["parameters", "law"], f"verify needs a sliding-mode law; {law_name!r} is not one")
        params = {}
        for p in law.params:
            value = values.get(p.name, p.default)
            try:
                params[p.name] = p.check(value)
            except ParameterError as exc:
                raise cfg.fail(["parameters", p.name], str(exc)) from None
        if values["wind_speed"] >= values["airspeed"]:
            raise cfg.fail(
                ["parameters", "wind_speed"],
                f"wind speed {values['wind_speed']:g} m/s is at or above the airspeed {values['airspeed']:g} m/s in some cases",
            )
        ic_name = values["initial_conditions"]
        spec: dict[str, Any] = {
            "schema": SCHEMA,
            "path": values["path"],
            "law": law_name,
            "params": params,
            "airspeed": float(values["airspeed"]),
            "wind_speed": float(values["wind_speed"]),
            "wind_direction_deg": float(values["wind_direction_deg"]),
            "initial_conditions": cfg.initial_conditions[ic_name],
            "compute": list(cfg.compute),
            "simulation": dict(cfg.simulation),
        }
        if "verify" in cfg.compute:
            spec["mu"] = float(values["mu"])
            spec["verify"] = dict(cfg.verify)
        if "ocp" in cfg.compute:
            spec["ocp"] = dict(cfg.ocp)
        key = case_key(spec)
        if key not in cases:
            cases[key] = Case(key, spec, {"initial_conditions": ic_name})
    if not cases:
        raise cfg.fail(["parameters"], "empty design: no cases")
    return list(cases.values())


# ---------------------------------------------------------------------------------------------------
# Computing one case (runs in a worker: a process of the pool, a Dask worker, or this process)
# ---------------------------------------------------------------------------------------------------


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
            return {"status": "skipped: the law did not settle from the first start", "effort_lower_bound": None, "gap": None}
    problem = OcpProblem(spec["path"], float(settle_by), case_starts(spec)[0], _model(spec), horizon=duration, intervals=o["intervals"])
    result = solve_ocp(
        problem, laws=[spec["law"]], law_params={spec["law"]: spec["params"]}, perturbations=o["perturbations"], refine=False
    )
    bound = result.effort_lower_bound
    effort = metrics.get("first_effort")
    return {
        "status": result.solver_status,
        "settle_by_s": float(settle_by),
        "effort_lower_bound": bound,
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
                result["ocp"] = {"status": f"{type(exc).__name__}: {' '.join(str(exc).split())}", "effort_lower_bound": None, "gap": None}
        status, error = "ok", None
    except AcvfError as exc:
        status, error = "error", f"{type(exc).__name__}: {' '.join(str(exc).split())}"
    except Exception as exc:  # a bug: report it, do not store it, so that a fixed rerun recomputes the case
        status, error = "crash", f"{type(exc).__name__}: {' '.join(str(exc).split())}"
    return {
        "status": status,
        "error": error,
        "result": _json_safe(result) if status == "ok" else None,
        "seconds": time.perf_counter() - started,
        "worker": worker,
    }


def _json_safe(value: Any) -> Any:
    if isinstance(value, dict):
        return {k: _json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_safe(v) for v in value]
    if isinstance(value, bool) or value is None or isinstance(value, (str, int)):
        return value
    try:
        number = float(value)
    except (TypeError, ValueError):
        return str(value)
    return number if math.isfinite(number) else None


# ---------------------------------------------------------------------------------------------------
# Store
# ---------------------------------------------------------------------------------------------------


class SweepStore:
    """The SQLite store of a sweep: one row per finished case, keyed by the case key.

    WAL journal, ``synchronous = FULL``, one transaction per case written; only the coordinating
    process writes. Open it as a context manager.
    """

    def __init__(self, path: str | os.PathLike[str]) -> None:
        self.path = Path(path)
        try:
            if self.path.parent and not self.path.parent.exists():
                self.path.parent.mkdir(parents=True, exist_ok=True)
            self.db = sqlite3.connect(str(self.path), timeout=30.0, isolation_level=None)
            self.db.execute("PRAGMA journal_mode=WAL")
            self.db.execute("PRAGMA synchronous=FULL")
            self.db.execute("PRAGMA busy_timeout=30000")
            self.db.executescript(
                """
                CREATE TABLE IF NOT EXISTS meta (name TEXT PRIMARY KEY, value TEXT NOT NULL);
                CREATE TABLE IF NOT EXISTS cases (
                    key TEXT PRIMARY KEY,
                    spec TEXT NOT NULL,
                    label TEXT NOT NULL,
                    status TEXT NOT NULL,
                    error TEXT,
                    result TEXT,
                    seconds REAL,
                    worker TEXT,
                    run_id TEXT,
                    finished_at REAL
                );
                CREATE TABLE IF NOT EXISTS runs (
                    run_id TEXT PRIMARY KEY,
                    started_at REAL,
                    finished_at REAL,
                    config_hash TEXT,
                    config TEXT,
                    scheduler TEXT,
                    cases_total INTEGER,
                    cases_computed INTEGER,
                    version TEXT
                );
                """
            )
            self.db.execute("INSERT OR IGNORE INTO meta (name, value) VALUES ('schema', ?)", (str(SCHEMA),))
        except sqlite3.DatabaseError as exc:
            raise ConfigError(f"cannot open the sweep store {self.path}: {exc}") from None

    def __enter__(self) -> SweepStore:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    def close(self) -> None:
        """Close the connection."""
        self.db.close()

    def done_keys(self, keys: Iterable[str]) -> set[str]:
        """The subset of ``keys`` that is in the store."""
        wanted = list(keys)
        found: set[str] = set()
        for i in range(0, len(wanted), 500):
            part = wanted[i : i + 500]
            rows = self.db.execute(f"SELECT key FROM cases WHERE key IN ({','.join('?' * len(part))})", part)
            found.update(row[0] for row in rows)
        return found

    def write(self, case: Case, outcome: Mapping[str, Any], run_id: str) -> bool:
        """Store one finished case in its own transaction; False if it was already there."""
        with self._transaction():
            cursor = self.db.execute(
                "INSERT INTO cases (key, spec, label, status, error, result, seconds, worker, run_id, finished_at) "
                "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?) ON CONFLICT(key) DO NOTHING",
                (
                    case.key,
                    json.dumps(case.spec, sort_keys=True, allow_nan=False),
                    json.dumps(case.label, sort_keys=True),
                    outcome["status"],
                    outcome.get("error"),
                    json.dumps(outcome.get("result"), allow_nan=False) if outcome.get("result") is not None else None,
                    outcome.get("seconds"),
                    outcome.get("worker"),
                    run_id,
                    time.time(),
                ),
            )
            return cursor.rowcount == 1

    def start_run(self, run_id: str, cfg: SweepConfig, scheduler: str, total: int) -> None:
        """Record the start of a run."""
        with self._transaction():
            self.db.execute(
                "INSERT INTO runs (run_id, started_at, config_hash, config, scheduler, cases_total, cases_computed, version) VALUES (?, ?, ?, ?, ?, ?, 0, ?)",
                (run_id, time.time(), cfg.digest(), json.dumps(cfg.canonical(), sort_keys=True), scheduler, total, __version__),
            )

    def finish_run(self, run_id: str, computed: int) -> None:
        """Record the end of a run."""
        with self._transaction():
            self.db.execute("UPDATE runs SET finished_at = ?, cases_computed = ? WHERE run_id = ?", (time.time(), computed, run_id))

    def rows(self, keys: Iterable[str] | None = None) -> list[dict[str, Any]]:
        """Stored cases (all, or those of ``keys`` in that order) as dicts with parsed spec, label and result."""
        if keys is None:
            cursor = self.db.execute("SELECT key, spec, label, status, error, result, seconds, worker, run_id FROM cases ORDER BY rowid")
            raw = list(cursor)
        else:
            order = list(keys)
            by_key = {}
            for i in range(0, len(order), 500):
                part = order[i : i + 500]
                cursor = self.db.execute(
                    f"SELECT key, spec, label, status, error, result, seconds, worker, run_id FROM cases WHERE key IN ({','.join('?' * len(part))})",
                    part,
                )
                by_key.update({row[0]: row for row in cursor})
            raw = [by_key[k] for k in order if k in by_key]
        out = []
        for key, spec, label, status, error, result, seconds, worker, run_id in raw:
            out.append(
                {
                    "key": key,
                    "spec": json.loads(spec),
                    "label": json.loads(label),
                    "status": status,
                    "error": error,
                    "result": json.loads(result) if result else None,
                    "seconds": seconds,
                    "worker": worker,
                    "run_id": run_id,
                }
            )
        return out

    def integrity(self) -> str:
        """``PRAGMA integrity_check`` ("ok" when the file is sound)."""
        return str(self.db.execute("PRAGMA integrity_check").fetchone()[0])

    def _transaction(self) -> Any:
        store = self

        class _Tx:
            def __enter__(self) -> None:
                store.db.execute("BEGIN IMMEDIATE")

            def __exit__(self, kind: Any, *rest: Any) -> None:
                store.db.execute("COMMIT" if kind is None else "ROLLBACK")

        return _Tx()


# ---------------------------------------------------------------------------------------------------
# Run
# ---------------------------------------------------------------------------------------------------


@dataclass
class SweepSummary:
    """What a run did: the contract keys ``cases_total``, ``cases_done``, ``cases_computed``, and more."""

    cases_total: int
    cases_done: int
    cases_computed: int
    cases_failed: int
    cases_errors: int
    seconds: float
    store: str
    scheduler: str
    config_hash: str
    run_id: str
    failures: list[str] = field(default_factory=list)
    export: str | None = None

    @property
    def cases_per_s(self) -> float | None:
        """Cases computed per second of the run (None when nothing was computed)."""
        return self.cases_computed / self.seconds if self.cases_computed and self.seconds > 0 else None

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return {
            "cases_total": self.cases_total,
            "cases_done": self.cases_done,
            "cases_computed": self.cases_computed,
            "cases_failed": self.cases_failed,
            "cases_errors": self.cases_errors,
            "seconds": round(self.seconds, 4),
            "cases_per_s": self.cases_per_s,
            "store": self.store,
            "scheduler": self.scheduler,
            "config_hash": self.config_hash,
            "run_id": self.run_id,
            "failures": self.failures[:20],
            "export": self.export,
        }


def _progress(total: int, enabled: bool) -> Any:
    from tqdm import tqdm

    return tqdm(total=total, unit="case", desc="sweep", file=sys.stderr, disable=not (enabled and sys.stderr.isatty()), smoothing=0.1)


def _local_results(cases: Sequence[Case], workers: int) -> Iterable[tuple[Case, dict[str, Any]]]:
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


def _dask_results(cases: Sequence[Case], address: str, timeout: float = 30.0) -> Iterable[tuple[Case, dict[str, Any]]]:
    """Results as they finish, from a ``dask.distributed`` scheduler at ``address``."""
    try:
        from distributed import Client, as_completed
    except ImportError:  # pragma: no cover
        raise ConfigError("--scheduler needs dask.distributed (pip install distributed)") from None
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


def run_sweep(
    cfg: SweepConfig,
    store: str | os.PathLike[str],
    *,
    scheduler: str | None = None,
    workers: int = 2,
    progress: bool = False,
    on_case: Callable[[Case, Mapping[str, Any]], None] | None = None,
    connect_timeout: float = 30.0,
) -> SweepSummary:
    """Compute every case of ``cfg`` that is not yet in ``store``, writing each as it finishes.

    Parameters
    ----------
    cfg
        The configuration (:func:`load_config`).
    store
        Path of the SQLite store (created if missing).
    scheduler
        ``"tcp://host:port"`` of a Dask scheduler; ``None`` runs locally.
    workers
        Local worker processes (0: in this process).
    progress
        Show a tqdm bar with ETA on stderr (when it is a terminal).
    on_case
        Called after each case is stored (for tests and callers that stream results).
    connect_timeout
        Seconds to wait for the Dask scheduler.
    """
    if scheduler is None and (int(workers) != workers or workers < 0):
        raise ParameterError(f"workers must be 0 or more, got {workers!r}")
    cases = plan(cfg)
    run_id = uuid.uuid4().hex[:12]
    mode = scheduler or (f"local processes x{workers}" if workers else "in-process")
    with SweepStore(store) as db:
        done = db.done_keys(c.key for c in cases)
        missing = [c for c in cases if c.key not in done]
        db.start_run(run_id, cfg, mode, len(cases))
        computed, failures = 0, []
        started = time.perf_counter()
        bar = _progress(len(missing), progress)
        try:
            if missing:
                stream = _dask_results(missing, scheduler, connect_timeout) if scheduler else _local_results(missing, int(workers))
                for case, outcome in stream:
                    if outcome["status"] == "crash":
                        failures.append(f"{case.key}: {outcome['error']}")
                    elif db.write(case, outcome, run_id):
                        computed += 1
                        if on_case is not None:
                            on_case(case, outcome)
                    bar.update(1)
        finally:
            bar.close()
        seconds = time.perf_counter() - started
        db.finish_run(run_id, computed)
        rows = db.rows(c.key for c in cases)
    return SweepSummary(
        cases_total=len(cases),
        cases_done=len(rows),
        cases_computed=computed,
        cases_failed=len(failures),
        cases_errors=sum(1 for r in rows if r["status"] == "error"),
        seconds=seconds,
        store=str(store),
        scheduler=mode,
        config_hash=cfg.digest(),
        run_id=run_id,
        failures=failures,
    )


# ---------------------------------------------------------------------------------------------------
# Export
# ---------------------------------------------------------------------------------------------------


def flatten_row(row: Mapping[str, Any]) -> dict[str, Any]:
    """One stored case as flat columns: key, status, parameters, then results (``metrics.settled_fraction`` ...)."""
    spec = row["spec"]
    flat: dict[str, Any] = {
        "key": row["key"],
        "status": row["status"],
        "error": row["error"],
        "path": spec["path"],
        "law": spec["law"],
        **{name: value for name, value in spec["params"].items()},
        "mu": spec.get("mu"),
        "airspeed": spec["airspeed"],
        "wind_speed": spec["wind_speed"],
        "wind_direction_deg": spec["wind_direction_deg"],
        "initial_conditions": row["label"].get("initial_conditions"),
        "seconds": row["seconds"],
        "worker": row["worker"],
    }
    for group, values in (row["result"] or {}).items():
        for name, value in values.items():
            flat[f"{group}.{name}"] = value
    return flat


def export_rows(rows: Sequence[Mapping[str, Any]], target: str | os.PathLike[str]) -> Path:
    """Write flattened rows to ``target`` (``.csv`` or ``.parquet``) atomically."""
    from acvf_design.fileio import atomic_write_bytes, atomic_write_text

    path = Path(target)
    flat = [flatten_row(r) for r in rows]
    columns: list[str] = []
    for item in flat:
        for name in item:
            if name not in columns:
                columns.append(name)
    suffix = path.suffix.lower()
    if suffix == ".csv":
        buffer = io.StringIO()
        writer = csv.DictWriter(buffer, fieldnames=columns, lineterminator="\n")
        writer.writeheader()
        for item in flat:
            writer.writerow({c: ("" if item.get(c) is None else item.get(c)) for c in columns})
        return atomic_write_text(path, buffer.getvalue())
    if suffix in (".parquet", ".pq"):
        import pyarrow as pa
        import pyarrow.parquet as pq

        table = pa.Table.from_pylist([{c: item.get(c) for c in columns} for item in flat])
        sink = io.BytesIO()
        pq.write_table(table, sink)
        return atomic_write_bytes(path, sink.getvalue())
    raise ParameterError(f"export file must end in .csv or .parquet, got {path.name!r}")


def export_sweep(cfg: SweepConfig, store: str | os.PathLike[str], target: str | os.PathLike[str]) -> Path:
    """Export the stored cases of ``cfg`` (in plan order) to CSV or Parquet."""
    with SweepStore(store) as db:
        rows = db.rows(c.key for c in plan(cfg))
    return export_rows(rows, target)


# ---------------------------------------------------------------------------------------------------
# Stability maps (the study of studies/stability_sweep.py, callable by the report)
# ---------------------------------------------------------------------------------------------------


@dataclass
class StabilityMaps:
    """Maps over (k, η) and over (wind speed, wind direction) of settled fraction, worst settling time, max V̇."""

    gains: dict[str, Any]
    winds: dict[str, Any]
    settings: dict[str, Any]

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form (None where a value does not exist)."""
        return _json_safe({"gains": self.gains, "winds": self.winds, "settings": self.settings})

    def plot(self) -> Any:
        """A 2 x 3 figure of heat maps; returns the matplotlib figure."""
        import matplotlib

        matplotlib.use("Agg", force=False)
        import matplotlib.pyplot as plt
        import numpy as np

        fig, axes = plt.subplots(2, 3, figsize=(13, 7.5), constrained_layout=True)
        quantities = (
            ("settled_fraction", "settled fraction"),
            ("worst_settling_time_s", "worst settling time (s)"),
            ("max_vdot", "max V̇ (composite)"),
        )
        for row, (grid, xname, yname, xlabel, ylabel) in enumerate(
            (
                (self.gains, "eta", "k", "η (rad/s)", "k (1/m)"),
                (self.winds, "wind_direction_deg", "wind_speed", "wind direction (deg)", "wind speed (m/s)"),
            )
        ):
            for col, (key, title) in enumerate(quantities):
                ax = axes[row][col]
                data = np.array([[np.nan if v is None else v for v in line] for line in grid[key]], dtype=float)
                limits = {"vmin": 0.0, "vmax": 1.0} if key == "settled_fraction" else {}
                image = ax.imshow(data, origin="lower", aspect="auto", cmap="viridis", **limits)
                ax.set_xticks(range(len(grid[xname])), [f"{v:g}" for v in grid[xname]])
                ax.set_yticks(range(len(grid[yname])), [f"{v:g}" for v in grid[yname]])
                ax.set_xlabel(xlabel)
                ax.set_ylabel(ylabel)
                ax.set_title(title)
                for (i, j), value in np.ndenumerate(data):
                    text, color = ("not settled", "k") if not np.isfinite(value) else (f"{value:.3g}", "w")
                    ax.text(j, i, text, ha="center", va="center", color=color, fontsize=8)
                fig.colorbar(image, ax=ax)
        return fig


def stability_maps(
    store: str | os.PathLike[str],
    *,
    path: str = "10*sin(0.05*x)",
    k_values: Sequence[float] = (0.06, 0.12, 0.24),
    eta_values: Sequence[float] = (0.5, 1.0, 2.0),
    wind_speeds: Sequence[float] = (0.0, 2.5, 5.0, 7.5),
    wind_directions_deg: Sequence[float] = (0.0, 90.0, 180.0, 270.0),
    starts: int = 16,
    start_box: Mapping[str, Sequence[float]] | None = None,
    duration: float = 20.0,
    dt: float = 1e-3,
    verify_samples: int = 4096,
    scheduler: str | None = None,
    workers: int = 2,
    progress: bool = False,
) -> StabilityMaps:
    """Run (or reuse from ``store``) the two grids and pivot them into maps.

    Each cell flies ``starts`` Sobol starts drawn in ``start_box`` (x, e, chi_deg) and samples the
    composite V̇; the gain map uses the paper's wind (5 m/s toward 30°), the wind map the paper's gains.
    """
    box = {"x": [-100.0, 100.0], "e": [-40.0, 40.0], "chi_deg": [-180.0, 180.0], **dict(start_box or {})}
    ic = {"random": int(starts), "x": list(box["x"]), "e": list(box["e"]), "chi_deg": list(box["chi_deg"]), "seed": 7}
    common = {
        "sweep": {"design": "grid", "compute": ["metrics", "verify"]},
        "initial_conditions": {"spread": ic},
        "simulation": {"duration": float(duration), "dt": float(dt)},
        "verify": {"samples": int(verify_samples)},
    }
    gains_cfg = config_from_dict(
        {**common, "parameters": {"path": path, "k": list(k_values), "eta": list(eta_values), "initial_conditions": "spread"}},
        "stability-gains",
    )
    winds_cfg = config_from_dict(
        {
            **common,
            "parameters": {
                "path": path,
                "wind_speed": list(wind_speeds),
                "wind_direction_deg": list(wind_directions_deg),
                "initial_conditions": "spread",
            },
        },
        "stability-winds",
    )
    summaries = [run_sweep(c, store, scheduler=scheduler, workers=workers, progress=progress) for c in (gains_cfg, winds_cfg)]

    def pivot(cfg: SweepConfig, row_name: str, col_name: str, rows_v: Sequence[float], cols_v: Sequence[float]) -> dict[str, Any]:
        with SweepStore(store) as db:
            stored = {r["key"]: r for r in db.rows(c.key for c in plan(cfg))}
        grid = {"settled_fraction": [], "worst_settling_time_s": [], "max_vdot": [], row_name: list(rows_v), col_name: list(cols_v)}
        by_values = {}
        for case in plan(cfg):
            spec = case.spec
            value_of = {
                "k": spec["params"].get("k"),
                "eta": spec["params"].get("eta"),
                "wind_speed": spec["wind_speed"],
                "wind_direction_deg": spec["wind_direction_deg"],
            }
            by_values[(value_of[row_name], value_of[col_name])] = stored.get(case.key)
        for r in rows_v:
            lines = {key: [] for key in ("settled_fraction", "worst_settling_time_s", "max_vdot")}
            for c in cols_v:
                row = by_values.get((float(r), float(c)))
                res = (row or {}).get("result") or {}
                lines["settled_fraction"].append(res.get("metrics", {}).get("settled_fraction"))
                lines["worst_settling_time_s"].append(res.get("metrics", {}).get("worst_settling_time_s"))
                lines["max_vdot"].append(res.get("verify", {}).get("max_vdot"))
            for key, line in lines.items():
                grid[key].append(line)
        return grid

    gains = pivot(gains_cfg, "k", "eta", [float(v) for v in k_values], [float(v) for v in eta_values])
    winds = pivot(winds_cfg, "wind_speed", "wind_direction_deg", [float(v) for v in wind_speeds], [float(v) for v in wind_directions_deg])
    settings = {
        "path": path,
        "starts": ic,
        "duration_s": duration,
        "dt": dt,
        "verify_samples": verify_samples,
        "runs": [s.to_dict() for s in summaries],
        "worst_settling_time": "largest settling time over the starts; None where some start did not settle",
        "max_vdot": "largest sampled composite Vdot of Theorem 1 over the verify box (x in [-150, 150] m, e in [-40, 40] m, every course)",
    }
    return StabilityMaps(gains, winds, settings)


__all__ = [
    "EXAMPLE_CONFIG",
    "Case",
    "StabilityMaps",
    "SweepConfig",
    "SweepStore",
    "SweepSummary",
    "case_key",
    "compute_case",
    "config_from_dict",
    "export_rows",
    "export_sweep",
    "load_config",
    "parse_config",
    "plan",
    "run_sweep",
    "stability_maps",
]
