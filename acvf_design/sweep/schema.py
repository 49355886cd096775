"""The sweep configuration as data: :class:`SweepConfig`, its keys and defaults, the example, the digest.

Parsing and checking a TOML text into a :class:`SweepConfig` is :mod:`acvf_design.sweep.config`;
this module is what the planner, the store and the parser share.
"""

from __future__ import annotations

import hashlib
import json
import re
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

from acvf_design.errors import ConfigError

#: Bumped when the meaning of a case's spec or result changes (old rows then no longer match).
#: 2: ``verify`` samples V̇ on the compiled kernel by default (``method = "full"``: the complete verification).
SCHEMA = 2
#: What a case can compute (the names of :data:`acvf_design.sweep.compute.COMPUTES`, in the order they run).
COMPUTE_CHOICES = ("metrics", "verify", "ocp", "fly")
#: Model options a case may set (``None``: the paper's model): acceleration limit (m/s²), bank limit (deg), roll lag (s).
MODEL_OPTIONS = ("a_max", "bank_limit_deg", "roll_tau_s")
#: Largest design planned unless ``[sweep] max_cases`` (or ``acvf sweep --max-cases``) says otherwise: a
#: planned case holds its spec in memory (:data:`PLAN_BYTES_PER_CASE`), so 200,000 cases are about 0.2 GB.
MAX_CASES = 200_000
#: Memory (bytes) of one planned case (its spec, label and key) and the time (s) planning it takes, for the estimates of
#: a refusal (measured by planning 20,000 cases of a two-gain grid).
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

    Attributes
    ----------
    design
        ``"grid"`` or ``"random"``.
    parameters
        Parameter name → list of values (grid axis or random choice) or ``{"min", "max"}`` (random uniform).
    initial_conditions
        Set name → ``{"starts": [[x, y, chi_deg], ...]}`` or ``{"random": n, "x", "e", "chi_deg", "seed"}``.
    compute
        Which of ``metrics``, ``verify``, ``ocp``, ``fly`` each case computes.
    fly
        The ``[fly]`` options (:data:`acvf_design.sweep.fly.FLY_KEYS`): airframe, its airspeed (m/s), scale
        (``"auto"``, ``"none"`` or s), turbulence and seed, bank limit (deg; ``None``: the case's), duration (s),
        guidance rate (Hz).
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
            **({"fly": self.fly} if "fly" in self.compute else {}),
        }

    def digest(self) -> str:
        """SHA-256 of :meth:`canonical`."""
        return canonical_digest(self.canonical())


def canonical_digest(data: Any) -> str:
    """SHA-256 (hex) of ``data`` as canonical JSON (sorted keys, no spaces, no NaN)."""
    return hashlib.sha256(json.dumps(data, sort_keys=True, separators=(",", ":"), allow_nan=False).encode("utf-8")).hexdigest()


__all__ = [
    "BUILTIN_INITIAL_CONDITIONS",
    "CASE_DEFAULTS",
    "CASE_PARAMETERS",
    "COMPUTE_CHOICES",
    "EXAMPLE_CONFIG",
    "MAX_CASES",
    "MAX_PLANNED_CASES",
    "MAX_PLANNED_CASES_ENV",
    "MAX_STARTS",
    "MODEL_OPTIONS",
    "PLAN_BYTES_PER_CASE",
    "PLAN_SECONDS_PER_CASE",
    "SCHEMA",
    "KeyLines",
    "SweepConfig",
    "canonical_digest",
]
