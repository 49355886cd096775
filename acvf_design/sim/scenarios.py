"""Scenarios as data: the paper's five cases shipped as TOML in ``acvf_design/sim/scenarios/``.

A scenario names a path, a start, the vehicle model, the horizon and step, the laws compared on it,
per-law parameter overrides and, where the paper publishes them, its numbers (``[published.LAW]``).
:func:`load_scenario` reads a shipped scenario by name or any TOML file by path and checks every key;
a bad file is a :class:`~acvf_design.errors.ConfigError` naming the file and the key.

File layout::

    name = "table1"
    title = "..."
    source = "..."
    path = "10*sin(0.05*x)"
    direction = "ccw"        # optional, implicit/parametric curves only: "ccw" or "cw" (default ccw)
    duration = 15.0          # s
    dt = 0.001               # s (optional, default 1 ms)
    laws = ["proposed", ...] # optional, default every registered law

    [start]                  # x, y in m, chi_deg in degrees
    x = -100.0
    y = -20.0
    chi_deg = 90.0

    [model]                  # airspeed, wind_speed in m/s, wind_direction_deg, optional a_max in m/s^2
    airspeed = 10.0
    wind_speed = 5.0
    wind_direction_deg = 30.0

    [params.LAW]             # optional overrides of LAW's parameters
    [published.LAW]          # optional published metrics (settling_time_s, control_effort, ...)

Scenarios on curves (``implicit: ...`` or ``parametric: ...`` paths, e.g. ``curve_circle``) are shipped
beside the paper's; :func:`scenario_names` lists them only when asked (``include_curves=True``), so the
paper's studies keep iterating over the paper's five cases. Fly a curve scenario through
:meth:`Scenario.spec`, which carries its direction.
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

from acvf_design.errors import AcvfError, ConfigError
from acvf_design.sim.model import Model

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

_TOP_KEYS = {"name", "title", "source", "path", "direction", "duration", "dt", "laws", "start", "model", "params", "published"}
_START_KEYS = {"x", "y", "chi_deg"}
_MODEL_KEYS = {"airspeed", "wind_speed", "wind_direction_deg", "a_max", "bank_limit_deg", "roll_tau_s"}
_PUBLISHED_KEYS = {"settling_time_s", "control_effort", "peak_accel", "final_error_m"}


@dataclass(frozen=True)
class Scenario:
    """One simulation case (see the module docstring for the file format).

    Attributes
    ----------
    name
        The scenario's name (a shipped one's is its file name without ``.toml``).
    title
        A one-line title for tables and figures.
    source
        Where the case comes from (the paper's table or figure, or ``"user scenario"``).
    path
        The path text (:func:`~acvf_design.paths.parse_path`).
    start
        ``(x, y, chi)`` with x, y in metres and chi in radians.
    model
        The vehicle model: airspeed, wind and the optional limits.
    duration
        The horizon, s.
    dt
        The integration step, s.
    laws
        Names of the laws compared on it.
    params
        ``{law name: {parameter: value}}`` overrides.
    published
        ``{law name: {metric: value}}`` as printed in the paper.
    direction
        ``"ccw"`` or ``"cw"`` for an implicit or parametric curve; ``None`` for the default.

    Examples
    --------
    >>> scenario = Scenario("demo", "A demo", "user scenario", "0.01*x**2", (-50.0, 0.0, 0.0), Model(), 10.0)
    >>> scenario.dt, scenario.law_params("proposed"), scenario.to_dict()["start"]
    (0.001, {}, {'x': -50.0, 'y': 0.0, 'chi_deg': 0.0})
    """

    name: str
    title: str
    source: str
    path: str
    start: tuple[float, float, float]
    model: Model
    duration: float
    dt: float = 1e-3
    laws: tuple[str, ...] = ()
    params: dict[str, dict[str, float]] = field(default_factory=dict)
    published: dict[str, dict[str, float]] = field(default_factory=dict)
    direction: str | None = None

    def spec(self) -> Any:
        """The parsed path with this scenario's direction (a :class:`~acvf_design.paths.language.PathSpec`)."""
        from acvf_design.paths import parse_path

        return parse_path(self.path, direction=self.direction)

    def law_params(self, law: str) -> dict[str, float]:
        """The parameter overrides of ``law`` in this scenario (empty where none)."""
        return dict(self.params.get(law, {}))

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready description."""
        return {
            "name": self.name,
            "title": self.title,
            "source": self.source,
            "path": self.path,
            "direction": self.direction,
            "start": {"x": self.start[0], "y": self.start[1], "chi_deg": round(math.degrees(self.start[2]), 9)},
            "model": {
                "airspeed": self.model.airspeed,
                "wind_speed": self.model.wind_speed,
                "wind_direction_deg": round(math.degrees(self.model.wind_direction), 9),
                "a_max": self.model.a_max,
            },
            "duration": self.duration,
            "dt": self.dt,
            "laws": list(self.laws),
            "params": self.params,
            "published": self.published,
        }


def _scenario_dir() -> Any:
    return resources.files("acvf_design.sim") / "scenarios"


def scenario_names(include_curves: bool = False) -> list[str]:
    """Names of the shipped scenarios, sorted: the paper's (explicit paths), and the curve ones when ``include_curves``.

    Parameters
    ----------
    include_curves
        Also list the scenarios on implicit and parametric curves.

    Returns
    -------
    list of str
        The names, each one :func:`load_scenario` takes.

    Examples
    --------
    >>> scenario_names()
    ['parabola1', 'parabola2', 'polynomial1', 'polynomial2', 'table1']
    >>> [name for name in scenario_names(include_curves=True) if name.startswith("curve")]
    ['curve_circle', 'curve_ellipse_parametric']
    """
    from acvf_design.paths import split_kind

    names = []
    for entry in _scenario_dir().iterdir():
        if not entry.name.endswith(".toml"):
            continue
        if not include_curves:
            path = tomllib.loads(entry.read_text(encoding="utf-8")).get("path", "")
            if isinstance(path, str) and split_kind(path)[0] != "explicit":
                continue
        names.append(entry.name[: -len(".toml")])
    return sorted(names)


def _number(where: str, table: dict[str, Any], key: str, *, positive: bool = False, required: bool = True) -> float | None:
    if key not in table:
        if required:
            raise ConfigError(f"{where}: missing key {key!r}")
        return None
    value = table[key]
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(float(value)):
        raise ConfigError(f"{where}: {key!r} must be a finite number, got {value!r}")
    if positive and value <= 0:
        raise ConfigError(f"{where}: {key!r} must be positive, got {value!r}")
    return float(value)


def _text(where: str, table: dict[str, Any], key: str, default: str | None = None) -> str:
    if key not in table:
        if default is None:
            raise ConfigError(f"{where}: missing key {key!r}")
        return default
    value = table[key]
    if not isinstance(value, str) or not value.strip():
        raise ConfigError(f"{where}: {key!r} must be non-empty text, got {value!r}")
    return value


def _table(where: str, data: dict[str, Any], key: str, allowed: set[str] | None, required: bool = True) -> dict[str, Any]:
    if key not in data:
        if required:
            raise ConfigError(f"{where}: missing table [{key}]")
        return {}
    table = data[key]
    if not isinstance(table, dict):
        raise ConfigError(f"{where}: {key!r} must be a table [{key}]")
    if allowed is not None:
        unknown = sorted(set(table) - allowed)
        if unknown:
            raise ConfigError(f"{where}: unknown key(s) {', '.join(unknown)} in [{key}]; allowed: {', '.join(sorted(allowed))}")
    return table


def parse_scenario(data: dict[str, Any], where: str = "scenario") -> Scenario:
    """A :class:`Scenario` from parsed TOML ``data``; ``where`` names the file in error messages.

    Every key is checked (see the module docstring for the layout); ``title`` defaults to the name,
    ``source`` to ``"user scenario"``, ``dt`` to 1 ms and ``laws`` to every registered law.

    Parameters
    ----------
    data
        The parsed TOML document.
    where
        What the messages call the document (its file).

    Returns
    -------
    Scenario
        The scenario, with the start course and the model's angles in radians.

    Raises
    ------
    ConfigError
        For an unknown or missing key, a bad path, value, law or parameter, naming ``where`` and the key.

    Examples
    --------
    >>> data = {
    ...     "name": "demo", "path": "0.01*x**2", "duration": 10.0, "laws": ["proposed", "l1"],
    ...     "start": {"x": -50.0, "y": 0.0, "chi_deg": 0.0},
    ...     "model": {"airspeed": 12.0, "wind_speed": 2.0, "wind_direction_deg": 90.0},
    ... }
    >>> scenario = parse_scenario(data, "demo.toml")
    >>> scenario.title, scenario.source, scenario.dt, scenario.laws
    ('demo', 'user scenario', 0.001, ('proposed', 'l1'))
    >>> del data["model"]["wind_direction_deg"]
    >>> parse_scenario(data, "demo.toml")
    Traceback (most recent call last):
    ...
    acvf_design.errors.ConfigError: demo.toml [model]: missing key 'wind_direction_deg'
    """
    from acvf_design.laws import get_law, law_names
    from acvf_design.paths import parse_path

    unknown = sorted(set(data) - _TOP_KEYS)
    if unknown:
        raise ConfigError(f"{where}: unknown key(s) {', '.join(unknown)}; allowed: {', '.join(sorted(_TOP_KEYS))}")
    name = _text(where, data, "name")
    path = _text(where, data, "path")
    direction = data.get("direction")
    if direction is not None and direction not in ("ccw", "cw"):
        raise ConfigError(f'{where}: \'direction\' must be "ccw" or "cw", got {direction!r}')
    try:
        parse_path(path, direction=direction)
    except AcvfError as exc:
        raise ConfigError(f"{where}: bad 'path': {exc}") from None
    duration = _number(where, data, "duration", positive=True)
    dt = _number(where, data, "dt", positive=True, required=False) or 1e-3
    start_table = _table(where, data, "start", _START_KEYS)
    start = tuple(_number(f"{where} [start]", start_table, key) for key in ("x", "y", "chi_deg"))
    model_table = _table(where, data, "model", _MODEL_KEYS)
    try:
        model = Model.from_degrees(
            _number(f"{where} [model]", model_table, "airspeed", positive=True),
            _number(f"{where} [model]", model_table, "wind_speed"),
            _number(f"{where} [model]", model_table, "wind_direction_deg"),
            _number(f"{where} [model]", model_table, "a_max", positive=True, required=False),
            bank_limit_deg=_number(f"{where} [model]", model_table, "bank_limit_deg", positive=True, required=False),
            roll_tau=_number(f"{where} [model]", model_table, "roll_tau_s", required=False) or 0.0,
        )
    except ConfigError:
        raise
    except AcvfError as exc:
        raise ConfigError(f"{where} [model]: {exc}") from None
    known = set(law_names())
    laws_value = data.get("laws", list(known))
    if not isinstance(laws_value, list) or not all(isinstance(item, str) for item in laws_value):
        raise ConfigError(f"{where}: 'laws' must be a list of law names")
    for item in laws_value:
        if item not in known:
            raise ConfigError(f"{where}: unknown law {item!r} in 'laws'; known laws: {', '.join(sorted(known))}")
    params: dict[str, dict[str, float]] = {}
    for law, values in _table(where, data, "params", None, required=False).items():
        if law not in known:
            raise ConfigError(f"{where}: unknown law {law!r} in [params]; known laws: {', '.join(sorted(known))}")
        if not isinstance(values, dict):
            raise ConfigError(f"{where}: [params.{law}] must be a table of parameter = number")
        names = set(p.name for p in get_law(law).params)
        for key in values:
            if key not in names:
                raise ConfigError(f"{where}: law {law!r} has no parameter {key!r} ([params.{law}]); it takes {', '.join(sorted(names))}")
        params[law] = {key: _number(f"{where} [params.{law}]", values, key) for key in values}
    published: dict[str, dict[str, float]] = {}
    for law, values in _table(where, data, "published", None, required=False).items():
        if law not in known:
            raise ConfigError(f"{where}: unknown law {law!r} in [published]; known laws: {', '.join(sorted(known))}")
        table = _table(f"{where} [published]", {law: values}, law, _PUBLISHED_KEYS)
        published[law] = {key: _number(f"{where} [published.{law}]", table, key) for key in table}
    x, y, chi_deg = start
    return Scenario(
        name=name,
        title=_text(where, data, "title", default=name),
        source=_text(where, data, "source", default="user scenario"),
        path=path,
        start=(x, y, math.radians(chi_deg)),
        model=model,
        duration=duration,
        dt=dt,
        laws=tuple(laws_value),
        params=params,
        published=published,
        direction=direction,
    )


def load_scenario(name: str | Path) -> Scenario:
    """The shipped scenario ``name`` (see :func:`scenario_names`) or the TOML file at path ``name``.

    Parameters
    ----------
    name
        A shipped scenario (``"table1"``, ``"parabola1"``, ``"curve_circle"``, ...), or the path of a TOML
        file (a :class:`~pathlib.Path`, or text ending in ``.toml`` or holding a ``/``).

    Returns
    -------
    Scenario
        The path, the start, the vehicle model, the horizon and step, the laws and the published values.

    Raises
    ------
    ConfigError
        For an unknown name, an unreadable or malformed file, or a bad key or value.

    Examples
    --------
    >>> scenario = load_scenario("table1")
    >>> scenario.path, scenario.start[:2], scenario.model.wind_speed
    ('10*sin(0.05*x)', (-100.0, -20.0), 5.0)
    """
    text_name = str(name)
    if isinstance(name, Path) or text_name.endswith(".toml") or "/" in text_name:
        file = Path(text_name)
        where = str(file)
        try:
            raw = file.read_bytes()
        except OSError as exc:
            raise ConfigError(f"cannot read scenario file {where}: {exc.strerror or exc}") from None
    else:
        if text_name not in scenario_names(include_curves=True):
            raise ConfigError(f"unknown scenario {text_name!r}; known scenarios: {', '.join(scenario_names(include_curves=True))}")
        where = f"scenario {text_name!r}"
        raw = (_scenario_dir() / f"{text_name}.toml").read_bytes()
    try:
        data = tomllib.loads(raw.decode("utf-8"))
    except UnicodeDecodeError:
        raise ConfigError(f"{where}: not UTF-8 text") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{where}: invalid TOML: {exc}") from None
    return parse_scenario(data, where)


__all__ = ["Scenario", "load_scenario", "parse_scenario", "scenario_names"]
