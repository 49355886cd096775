"""Option types and parsing shared by the commands: start, wind, gains, the vehicle model, JSON output."""

from __future__ import annotations

import json
import math
from typing import Annotated, Any

import typer

from acvf_design.errors import ParameterError

JsonOption = Annotated[bool, typer.Option("--json", help="Print one JSON object on stdout instead of text.")]
PathOption = Annotated[
    str,
    typer.Option(
        "--path",
        help='Path y = f(x), e.g. "10*sin(0.05*x)"; or a curve "implicit: x**2 + y**2 - 2500" or '
        '"parametric: 80*cos(t), 40*sin(t); t in [0, 2*pi]".',
    ),
]
DirectionOption = Annotated[
    str | None,
    typer.Option(
        "--direction",
        help="ccw or cw: the rotation sense an implicit or parametric curve is flown in (default ccw; "
        "explicit paths are always flown toward +x).",
    ),
]
StartOption = Annotated[
    str, typer.Option("--start", help="Start X,Y,CHI_DEG (m, m, degrees); write --start=-100,-20,90 for negative numbers.")
]
AirspeedOption = Annotated[float, typer.Option("--airspeed", help="Airspeed v_a (m/s).")]
WindOption = Annotated[
    str, typer.Option("--wind", help="Steady wind SPEED,DIR_DEG: m/s, and the direction the air moves toward (deg from +x, CCW).")
]
LawOption = Annotated[str, typer.Option("--law", help="Guidance law (see `acvf laws`).")]
KOption = Annotated[float | None, typer.Option("--k", help="Vector-field gain k (1/m); default the law's.")]
EtaOption = Annotated[float | None, typer.Option("--eta", help="Sliding-mode gain η (rad/s); default the law's.")]
EpsOption = Annotated[float | None, typer.Option("--eps", help="Boundary-layer width ε (rad); default the law's.")]
AlphaOption = Annotated[float | None, typer.Option("--alpha", help="Course-model constant α (1/s); default 1 (it cancels).")]
ParamOption = Annotated[list[str] | None, typer.Option("--param", help="Any other law parameter NAME=VALUE (repeatable).")]
DurationOption = Annotated[
    float | None,
    typer.Option(
        "--duration", help="Simulated time (s); default 15 for y = f(x) (Table I's horizon), 30 for implicit and parametric curves."
    ),
]

StepOption = Annotated[float, typer.Option("--dt", help="RK4 step (s).")]
AmaxOption = Annotated[float | None, typer.Option("--a-max", help="Limit on |a_u| (m/s²); default none, as in the paper.")]
BankLimitOption = Annotated[
    float | None,
    typer.Option(
        "--bank-limit",
        help="Bank limit φ_max (deg, 0-90): every law's command is flown as a coordinated turn with |φ| <= φ_max; "
        "default none, the paper's model.",
    ),
]
RollTauOption = Annotated[
    float, typer.Option("--roll-tau", help="Roll time constant τ_φ (s) of a first-order lag on the bank; 0 = instantaneous.")
]


def build_model(
    airspeed: float, wind: str, a_max: float | None = None, bank_limit: float | None = None, roll_tau: float = 0.0
) -> Any:
    """The :class:`~acvf_design.sim.model.Model` of the command-line values (``--wind`` text, ``--bank-limit`` in degrees)."""
    from acvf_design.sim.model import Model

    speed, direction = parse_wind(wind)
    return Model.from_degrees(airspeed, speed, direction, a_max, bank_limit_deg=bank_limit, roll_tau=roll_tau)


def with_bank(scenario: Any, bank_limit: float | None = None, roll_tau: float = 0.0) -> Any:
    """``scenario`` (a :class:`~acvf_design.sim.scenarios.Scenario`) with the command line's bank limit (deg) and roll lag (s)."""
    import dataclasses

    if bank_limit is None and roll_tau == 0.0:
        return scenario
    model = scenario.model
    bank = None if bank_limit is None else math.radians(bank_limit)
    return dataclasses.replace(scenario, model=type(model)(model.airspeed, model.wind_speed, model.wind_direction, model.a_max, bank, roll_tau))


def emit(payload: dict[str, Any], as_json: bool, text: str) -> None:
    """Print ``payload`` as one JSON object (NaN refused), or ``text`` for people."""
    if as_json:
        typer.echo(json.dumps(payload, indent=2, allow_nan=False))
    else:
        typer.echo(text)


def parse_numbers(text: str, count: int, what: str) -> tuple[float, ...]:
    """``"a,b,c"`` as ``count`` finite floats, or a :class:`ParameterError` naming ``what``."""
    parts = [p.strip() for p in text.split(",")]
    if len(parts) != count:
        raise ParameterError(f"{what} needs {count} comma-separated numbers, got {text!r}")
    try:
        values = tuple(float(p) for p in parts)
    except ValueError:
        raise ParameterError(f"{what} needs {count} comma-separated numbers, got {text!r}") from None
    if not all(math.isfinite(v) for v in values):
        raise ParameterError(f"{what} must be finite, got {text!r}")
    return values


def parse_start(text: str) -> tuple[float, float, float]:
    """``"X,Y,CHI_DEG"`` as ``(x, y, chi)`` with chi in radians; X and Y within ±1e7 m (:data:`~acvf_design.sim.limits.MAX_BOX_M`)."""
    from acvf_design.sim.limits import MAX_BOX_M

    x, y, chi_deg = parse_numbers(text, 3, "--start X,Y,CHI_DEG")
    for name, value in (("X", x), ("Y", y)):
        if abs(value) > MAX_BOX_M:
            raise ParameterError(f"--start {name} = {value:g} m is beyond ±{MAX_BOX_M:g} m, the largest coordinate a run takes")
    return x, y, math.radians(chi_deg)


def parse_wind(text: str) -> tuple[float, float]:
    """``"SPEED,DIR_DEG"`` as ``(speed, direction in degrees)``."""
    speed, direction = parse_numbers(text, 2, "--wind SPEED,DIR_DEG")
    if speed < 0:
        raise ParameterError(f"wind speed must be non-negative, got {speed:g} m/s")
    return speed, direction


def gather_params(law_param_names: tuple[str, ...], named: dict[str, float | None], extra: list[str] | None) -> dict[str, float]:
    """Law parameters from the named options (``--k`` ...) and ``--param NAME=VALUE``; unknown names are errors."""
    params: dict[str, float] = {}
    for name, value in named.items():
        if value is None:
            continue
        if name not in law_param_names:
            raise ParameterError(f"this law has no parameter {name!r}; it takes {', '.join(law_param_names)}")
        params[name] = value
    for item in extra or []:
        name, sep, value = item.partition("=")
        name = name.strip()
        if not sep or not name:
            raise ParameterError(f"--param needs NAME=VALUE, got {item!r}")
        if name not in law_param_names:
            raise ParameterError(f"this law has no parameter {name!r}; it takes {', '.join(law_param_names)}")
        try:
            params[name] = float(value)
        except ValueError:
            raise ParameterError(f"--param {name} needs a number, got {value!r}") from None
    return params
