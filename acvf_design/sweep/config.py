"""A sweep's configuration: TOML text or nested dicts checked into a :class:`SweepConfig`, and the cases it plans.

Every error is one :class:`~acvf_design.errors.ConfigError` line naming the key and its line. The check
ends by planning the design (:func:`plan`), so an empty or unflyable design fails at load time.

**Planning** expands the design (a grid, or random draws) into :class:`Case` objects. A case's key is the
SHA-256 of its canonical spec (what is computed and how, never labels), so equal cases merge and a store
recognises the cases it already holds. A design too large to hold in memory is refused before any case is
built, with the memory and time planning it would take.
"""

from __future__ import annotations

import copy
import hashlib
import itertools
import json
import math
import os
import re
import sys
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Any

from acvf_design.errors import AcvfError, ConfigError, ParameterError
from acvf_design.sweep.compute import COMPUTES, FLY_DEFAULTS, FLY_KEYS, case_options, default_airspeed, flight_setup
from acvf_design.workload import human_bytes

#: Bumped when the meaning of a case's spec or result changes (old rows then no longer match).
#: 2: ``verify`` samples V̇ on the compiled kernel by default (``method = "full"``: the complete verification).
SCHEMA = 2
#: Model options a case may set (``None``: the paper's model): acceleration limit (m/s²), bank limit (deg), roll lag (s).
MODEL_OPTIONS = ("a_max", "bank_limit_deg", "roll_tau_s", "roll_rate_limit_deg_s", "roll_delay_s")
#: Largest design planned unless ``[sweep] max_cases`` (or ``acvf sweep --max-cases``) says otherwise: a
#: planned case holds its spec in memory (:data:`PLAN_BYTES_PER_CASE`), so 200,000 cases are about 0.2 GB.
MAX_CASES = 200_000
#: Memory (bytes) of one planned case (its spec, label and key) and the time (s) planning it takes, for the estimates of
#: a refusal.
PLAN_BYTES_PER_CASE = 1_100
PLAN_SECONDS_PER_CASE = 150e-6
#: The most cases a plan may hold in memory, whatever ``max_cases`` says (~2.2 GB and ~5 min of planning), unless the
#: environment variable :data:`MAX_PLANNED_CASES_ENV` raises it: a larger sweep is split into several configs.
MAX_PLANNED_CASES = 2_000_000
MAX_PLANNED_CASES_ENV = "ACVF_MAX_PLANNED_CASES"
#: Largest initial-condition set of one case unless ``[sweep] max_starts`` says otherwise (a batch holds its starts' state).
MAX_STARTS = 1_000_000
#: Parameters of a case besides the laws' own gains.
CASE_PARAMETERS = ("path", "law", "mu", "airspeed", "wind_speed", "wind_direction_deg", "initial_conditions", *MODEL_OPTIONS)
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

#: A valid configuration of 216 cases (what ``acvf sweep --example`` prints).
EXAMPLE_CONFIG = """\
# acvf sweep example: 216 cases (3 k x 3 eta x 3 wind speeds x 4 wind directions x 2 paths),
# closed-loop metrics from the Table I start plus a 4096-sample Lyapunov check per case.
# Run:    acvf sweep example.toml --store example.sqlite
# Resume: run the same command again (only missing cases are computed).
# Export: acvf sweep example.toml --store example.sqlite --export example.parquet

[sweep]
name = "example"
design = "grid"            # "grid": every combination; "random": `cases` draws (lists: choice, {min, max}: uniform)
compute = ["metrics", "verify"]   # any of "metrics", "verify", "ocp", "fly" (a JSBSim 6-DoF flight, see [fly])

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
method = "sample"          # "sample": composite V-dot on the compiled kernel; "full": the complete `acvf verify` per case
samples = 4096
x = [-150.0, 150.0]
e = [-40.0, 40.0]
chi_deg = [-180.0, 180.0]
"""


class KeyLines:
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

    :func:`load_config`, :func:`parse_config` and :func:`config_from_dict` build one and check every value
    (the TOML keys are those of the tables named below); constructing one directly checks nothing.

    Attributes
    ----------
    design
        ``[sweep] design``: ``"grid"`` (every combination of the parameters' lists) or ``"random"``
        (``cases`` independent draws).
    cases
        ``[sweep] cases``: the number of draws of a random design (at least 1); ``None`` for a grid, whose
        size is the product of its axes.
    max_cases
        ``[sweep] max_cases`` (or ``acvf sweep --max-cases``): the most cases the design may have
        (:data:`MAX_CASES` by default), refused before any case is built; at most
        :func:`planned_cases_limit`.
    max_starts
        ``[sweep] max_starts``: the most starts a ``random = n`` initial-condition set may draw per case
        (:data:`MAX_STARTS` by default).
    seed
        ``[sweep] seed``: the seed of a random design's draws (a NumPy generator: a uniform draw for each
        ``{min, max}`` parameter, a uniform choice for each list); a grid does not use it.
    name
        ``[sweep] name``: the sweep's name, a label (not part of :meth:`canonical`, so it changes no case's key
        and not the digest).
    compute
        Which of ``metrics``, ``verify``, ``ocp``, ``fly`` each case computes, in that order (``ocp`` adds
        ``metrics``).
    parameters
        Parameter name → list of values (grid axis or random choice) or ``{"min", "max"}`` (random uniform).
    initial_conditions
        Set name → ``{"starts": [[x, y, chi_deg], ...]}`` or ``{"random": n, "x", "e", "chi_deg", "seed"}``
        (m, m, deg).
    simulation
        ``[simulation]``: ``duration`` (s) of each case's kinematic runs and their RK4 step ``dt`` (s);
        15 s and 1 ms by default.
    verify
        ``[verify]``, filled in with its defaults by the check: ``method`` (``"sample"``: V̇ sampled on the
        compiled kernel; ``"full"``: :func:`acvf_design.analysis.verify.verify` of each case), ``samples``,
        the box ``x`` and ``e`` (``[low, high]``, m) and ``chi_deg`` (deg), the sampling ``seed``, and for
        ``"full"`` only ``refine``, ``certify``, ``e_min`` (m) and ``worst``. Empty when built directly.
    ocp
        ``[ocp]``, filled in with its defaults by the check: ``settle_by`` (``"law"``: the law's first
        settling time, or a time in s), ``intervals`` (the transcription's N) and ``perturbations``
        (perturbed starts per law start). Empty when built directly.
    fly
        The ``[fly]`` options (:data:`acvf_design.sweep.compute.FLY_KEYS`): airframe, its airspeed (m/s), scale
        (``"auto"``, ``"none"`` or s), turbulence and seed, bank limit (deg; ``None``: the case's), duration (s),
        guidance rate (Hz).
    source
        The configuration's name in error messages (its file's path, or ``"<config>"``).
    lines
        The line of each key of the TOML text (:class:`KeyLines`), for error messages; none for a
        configuration not read from text.

    Examples
    --------
    A random design of three draws of ``k``, read from TOML text:

    >>> text = '[sweep]\\ndesign = "random"\\ncases = 3\\nseed = 7\\n\\n[parameters]\\nk = {min = 0.06, max = 0.24}\\n'
    >>> cfg = parse_config(text, "s.toml")
    >>> cfg.design, cfg.cases, cfg.seed, cfg.parameters
    ('random', 3, 7, {'k': {'min': 0.06, 'max': 0.24}})
    >>> cfg.simulation, cfg.ocp
    ({'duration': 15.0, 'dt': 0.001}, {'settle_by': 'law', 'intervals': 750, 'perturbations': 0})
    >>> len(plan(cfg))
    3
    >>> cfg.where("sweep", "cases")
    's.toml: sweep.cases (line 3)'
    """

    design: str = "grid"
    cases: int | None = None
    max_cases: int = MAX_CASES
    max_starts: int = MAX_STARTS
    seed: int = 0
    name: str = "sweep"
    compute: tuple[str, ...] = ("metrics",)
    parameters: dict[str, Any] = field(default_factory=dict)
    initial_conditions: dict[str, dict[str, Any]] = field(default_factory=dict)
    simulation: dict[str, float] = field(default_factory=lambda: {"duration": 15.0, "dt": 1e-3})
    verify: dict[str, Any] = field(default_factory=dict)
    ocp: dict[str, Any] = field(default_factory=dict)
    fly: dict[str, Any] = field(default_factory=dict)
    source: str = "<config>"
    lines: KeyLines = field(default_factory=lambda: KeyLines(None), repr=False)

    def where(self, *key: str) -> str:
        """``"<source>: a.b (line N)"`` for error messages.

        Parameters
        ----------
        *key
            The key's parts (``"sweep", "cases"``).

        Returns
        -------
        str
            The source, the dotted key and its line when known.
        """
        line = self.lines.line(key)
        return f"{self.source}: {'.'.join(key)}" + (f" (line {line})" if line else "")

    def fail(self, key: Sequence[str], message: str) -> ConfigError:
        """A one-line :class:`ConfigError` naming ``key`` and its line.

        Parameters
        ----------
        key
            The key's parts.
        message
            What is wrong with it.

        Returns
        -------
        ConfigError
            The error, to raise.

        Examples
        --------
        >>> SweepConfig(source="s.toml").fail(["sweep", "cases"], "must be positive")
        ConfigError('s.toml: sweep.cases: must be positive')
        """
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
            **({"fly": self.fly} if "fly" in self.compute else {}),
        }

    def digest(self) -> str:
        """SHA-256 of :meth:`canonical`."""
        return canonical_digest(self.canonical())


def canonical_digest(data: Any) -> str:
    """SHA-256 (hex) of ``data`` as canonical JSON (sorted keys, no spaces, no NaN)."""
    return hashlib.sha256(json.dumps(data, sort_keys=True, separators=(",", ":"), allow_nan=False).encode("utf-8")).hexdigest()


# ---- planning: the design expanded into keyed cases ----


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

    Examples
    --------
    >>> case = plan(parse_config("[parameters]\\nk = [0.08, 0.12]\\n"))[0]
    >>> len(case.key), case.spec["params"]["k"], case.label
    (32, 0.08, {'initial_conditions': 'table1'})
    """

    key: str
    spec: dict[str, Any]
    label: dict[str, Any]


def case_key(spec: Mapping[str, Any]) -> str:
    """The key of a case spec: SHA-256 of its canonical JSON, 32 hex characters.

    Parameters
    ----------
    spec
        The case's spec (JSON-ready: no NaN).

    Returns
    -------
    str
        The first 32 hex characters of the digest.

    Examples
    --------
    >>> case_key({"path": "10*sin(0.05*x)", "law": "proposed"})
    '1965278183b62719935337ce5cdb7ce6'
    """
    return canonical_digest(spec)[:32]


def design_size(cfg: SweepConfig) -> int:
    """Number of draws of the design before duplicates merge (the grid's product, or the random design's ``cases``), without expanding it."""
    if cfg.design != "grid":
        return int(cfg.cases or 0)
    size = 1
    for axis in cfg.parameters.values():
        size *= max(1, len(axis)) if isinstance(axis, list) else 1
    return size


def planned_cases_limit() -> int:
    """The most cases a plan may hold in memory: ``$ACVF_MAX_PLANNED_CASES``, else :data:`MAX_PLANNED_CASES`.

    Returns
    -------
    int
        The ceiling in force.

    Raises
    ------
    ConfigError
        When the environment variable is not a positive whole number.

    Examples
    --------
    >>> planned_cases_limit() >= 1
    True
    """
    text = os.environ.get(MAX_PLANNED_CASES_ENV)
    if not text:
        return MAX_PLANNED_CASES
    try:
        value = int(float(text))
    except (ValueError, OverflowError):
        value = 0
    if value < 1:
        raise ConfigError(f"{MAX_PLANNED_CASES_ENV} must be a positive whole number of cases, got {text!r}")
    return value


def plan_cost(cases: float) -> str:
    """The memory and time of planning ``cases`` cases, in words (the estimate of a refusal).

    Examples
    --------
    >>> plan_cost(1e9)
    '~1.1 TB of memory and ~42 h to plan'
    """
    seconds = float(cases) * PLAN_SECONDS_PER_CASE
    unit, size = next((u, n) for u, n in (("days", 86400.0), ("h", 3600.0), ("min", 60.0), ("s", 0.0)) if seconds >= n * 2 or n == 0.0)
    value = seconds / size if size else seconds
    time_text = f"{value:.2g} {unit}" if value < 10 else f"{value:,.0f} {unit}"
    return f"~{human_bytes(float(cases) * PLAN_BYTES_PER_CASE)} of memory and ~{time_text} to plan"


def check_max_cases(cfg: SweepConfig, key: Sequence[str] = ("sweep", "max_cases")) -> None:
    """Refuse ``cfg.max_cases`` above what planning can hold in memory (:func:`planned_cases_limit`), naming ``key``.

    Parameters
    ----------
    cfg
        The configuration (its ``max_cases`` already read).
    key
        Where the limit was given, for the message (``["sweep", "max_cases"]`` or ``["--max-cases"]``).

    Raises
    ------
    ConfigError
        Above the ceiling, with the memory and time a design that size would take to plan.
    """
    ceiling = planned_cases_limit()
    if cfg.max_cases > ceiling:
        raise cfg.fail(
            list(key),
            f"max_cases = {cfg.max_cases:,} is above the {ceiling:,} cases a plan can hold in memory (a design that size: "
            f"{plan_cost(cfg.max_cases)}); split the sweep into several configs or raise the ceiling with {MAX_PLANNED_CASES_ENV}=N",
        )


def check_size(cfg: SweepConfig) -> int:
    """The design's size (:func:`design_size`), refused before any case is built when it is too large.

    Parameters
    ----------
    cfg
        The configuration.

    Returns
    -------
    int
        The number of draws of the design.

    Raises
    ------
    ConfigError
        When the size is above ``cfg.max_cases`` or above the ceiling a plan can hold (:func:`planned_cases_limit`),
        with the memory and time planning it would take and how to raise the limit.
    """
    size = design_size(cfg)
    key = ["sweep", "cases"] if cfg.design == "random" else ["parameters"]
    ceiling = planned_cases_limit()
    limit = min(cfg.max_cases, ceiling)
    if size > limit:
        if size <= ceiling:
            advice = "split the sweep or raise [sweep] max_cases (acvf sweep --max-cases)"
        else:
            advice = (
                f"split the sweep into several configs ([sweep] max_cases goes up to {ceiling:,}, what a plan can hold in memory; "
                f"{MAX_PLANNED_CASES_ENV}=N raises that)"
            )
        raise cfg.fail(key, f"the design has {size:,} cases ({plan_cost(size)}), above the limit of {limit:,} cases; {advice}")
    return size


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


def _fly_spec(cfg: SweepConfig, spec: Mapping[str, Any], model: Mapping[str, Any]) -> dict[str, Any]:
    """The ``fly`` entry of a case (the ``[fly]`` options resolved for it), or a :class:`ConfigError` for a flight the airframe refuses."""
    options = case_options(cfg.fly, spec["airspeed"], model)
    try:
        flight_setup({**spec, "fly": options})
    except ParameterError as exc:
        raise cfg.fail(["fly", "airspeed"], f"in some cases: {' '.join(str(exc).split())}") from None
    return options


def plan(cfg: SweepConfig) -> list[Case]:
    """Expand the design into cases (duplicates — e.g. a gain the law does not take — merged).

    Parameters
    ----------
    cfg
        The checked configuration.

    Returns
    -------
    list of Case
        The distinct cases, in the order of the design's draws.

    Raises
    ------
    ConfigError
        For a design larger than ``cfg.max_cases`` (:func:`check_size`, before anything is expanded), an
        empty design or a case that cannot be flown (wind at or above airspeed, a law without the manifold
        that ``verify`` needs), naming the key.

    Examples
    --------
    >>> cases = plan(parse_config("[parameters]\\nk = [0.12, 0.24]\\n"))
    >>> [case.spec["params"]["k"] for case in cases]
    [0.12, 0.24]
    """
    from acvf_design.laws import SlidingModeLaw, get_law

    check_size(cfg)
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
            from acvf_design.sim.model import Model

            bank = values.get("bank_limit_deg")
            try:  # from the airspeed up the heading form flies it, with a bank limit and up to 1.5 v_a
                Model(
                    float(values["airspeed"]),
                    float(values["wind_speed"]),
                    0.0,
                    values.get("a_max"),
                    None if bank is None else math.radians(float(bank)),
                )
            except ParameterError as exc:
                raise cfg.fail(["parameters", "wind_speed"], str(exc)) from None
        model = {name: float(values[name]) for name in MODEL_OPTIONS if values.get(name) is not None}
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
        if model:
            spec["model"] = model
        if "verify" in cfg.compute:
            spec["mu"] = float(values["mu"])
            spec["verify"] = dict(cfg.verify)
        if "ocp" in cfg.compute:
            spec["ocp"] = dict(cfg.ocp)
        if "fly" in cfg.compute:
            spec["fly"] = _fly_spec(cfg, spec, model)
        key = case_key(spec)
        if key not in cases:
            cases[key] = Case(key, spec, {"initial_conditions": ic_name})
    if not cases:
        raise cfg.fail(["parameters"], "empty design: no cases")
    return list(cases.values())


# ---- reading and checking a configuration ----

#: The computes a config may name (the registry's, in the order they run).
COMPUTE_CHOICES = tuple(COMPUTES)
#: ``[verify] method``: the sampled V̇ on the compiled kernel, or the complete verification of each case.
VERIFY_METHODS = ("sample", "full")

_TOP_LEVEL = {
    "sweep": ("design", "cases", "seed", "compute", "name", "max_cases", "max_starts"),
    "parameters": None,  # checked against the parameter names
    "initial_conditions": None,  # one table per named set
    "simulation": ("duration", "dt", "band"),
    "verify": ("method", "samples", "x", "e", "chi_deg", "refine", "certify", "e_min", "seed", "worst"),
    "ocp": ("settle_by", "intervals", "perturbations"),
    "fly": FLY_KEYS,
}
_IC_KEYS = ("starts", "random", "x", "e", "chi_deg", "seed")


def _law_parameter_names() -> dict[str, list[str]]:
    from acvf_design.laws import get_law, law_names

    return {name: [p.name for p in get_law(name).params] for name in law_names()}


def load_config(path: str | os.PathLike[str], max_cases: int | None = None) -> SweepConfig:
    """Read and check a TOML sweep configuration (``acvf sweep --example`` prints one).

    Parameters
    ----------
    path
        The TOML file.
    max_cases
        The most cases the design may have, overriding ``[sweep] max_cases``; ``None`` keeps the config's.

    Returns
    -------
    SweepConfig
        The checked configuration (its design already planned once, so an unflyable one fails here).

    Raises
    ------
    ConfigError
        For unreadable or malformed TOML (with tomllib's line and column), an unknown key (with its
        line), a bad value, or an empty design.

    Examples
    --------
    >>> import tempfile
    >>> folder = Path(tempfile.mkdtemp())
    >>> _ = (folder / "sweep.toml").write_text("[parameters]\\nk = [0.12, 0.24]\\n", encoding="utf-8")
    >>> load_config(folder / "sweep.toml").parameters
    {'k': [0.12, 0.24]}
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
    """Parse TOML ``text`` into a checked :class:`SweepConfig`.

    Parameters
    ----------
    text
        The TOML text.
    source
        Its name in error messages.
    max_cases
        The most cases the design may have, overriding ``[sweep] max_cases``; ``None`` keeps the config's.

    Returns
    -------
    SweepConfig
        The checked configuration.

    Raises
    ------
    ConfigError
        As :func:`load_config`.

    Examples
    --------
    >>> parse_config("[parameters]\\nk = [0.12, 0.24]\\n").compute
    ('metrics',)
    """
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
    :data:`MAX_CASES`) before anything is expanded.

    Parameters
    ----------
    data
        The tables: ``sweep``, ``parameters``, ``initial_conditions``, ``simulation``, ``verify``, ``ocp``, ``fly``.
    source
        The configuration's name in error messages.
    lines
        The line of each key in the TOML text (:class:`KeyLines`), for error messages; ``None`` for none.
    max_cases
        The most cases the design may have, overriding ``[sweep] max_cases``; ``None`` keeps the config's.

    Returns
    -------
    SweepConfig
        The checked configuration.

    Raises
    ------
    ConfigError
        For an unknown table or key, a bad value, an empty or too large design, or a case that cannot be flown.

    Examples
    --------
    >>> cfg = config_from_dict({"parameters": {"wind_speed": [0.0, 5.0]}, "simulation": {"duration": 10.0}})
    >>> cfg.parameters, cfg.simulation
    ({'wind_speed': [0.0, 5.0]}, {'duration': 10.0, 'dt': 0.001})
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
    if "band" in sim:  # only when given: the case keys of a sweep without it stay as they were
        cfg.simulation["band"] = _positive(cfg, ["simulation", "band"], sim["band"])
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
    from acvf_design.sixdof.guided_flight import TURBULENCE, FlightSetup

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
    elif name in ("roll_tau_s", "roll_delay_s"):
        if number < 0:
            raise cfg.fail(key, f"{name} must be non-negative, got {number:g} s")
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


__all__ = [
    "EXAMPLE_CONFIG",
    "Case",
    "SweepConfig",
    "case_key",
    "config_from_dict",
    "load_config",
    "parse_config",
    "plan",
]
