"""The flight-stack program: a guidance program in the caller's frame, with the commands an autopilot uses.

:func:`flight_program` wraps the toolkit's guidance program (x/y frame, course counter-clockwise from +x)
into one whose inputs are in the chosen frame and whose outputs are what a flight stack consumes:

- ``frame="xy"``: inputs ``x, y`` (m), ``chi`` (rad, counter-clockwise from +x), wind ``wind_x, wind_y``;
- ``frame="ned"``: inputs ``north, east`` (m), ``course`` (rad, clockwise from north), wind ``wind_n, wind_e``.
  The map is :mod:`acvf_design.frames`' (``x = east, y = north, chi = pi/2 - course``, the same physical
  plane), so e > 0 is still the right of the direction of travel and a positive turn rate is clockwise (a
  right turn).

Outputs: ``e`` (m), ``chi_t, chi_d, chi_c`` (rad, frame, wrapped to (-pi, pi]), ``chi_tilde`` (rad),
``omega`` (commanded course rate, rad/s, positive toward increasing course), ``a_u = v_g omega`` (m/s²),
``phi_c = atan(v_g omega / (g cos(chi - psi)))`` (rad, positive toward increasing course) with the crab
cosine ``cos(chi - psi) = sqrt(v_a² - (w × c)²)/v_a``, ``c = (cos chi, sin chi)``, computed here from the
airspeed and wind the caller passes (``v_a <= 0`` leaves the crab term out: ``atan(v_g omega / g)``),
limited to ``±bank_limit`` when one is given (``bank_limited`` = 1 then), the curve's flags, and
``flags``: the status bits the program itself can decide (guard, reseed, bank limit, wind); the
backends add the non-finite bits.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import sympy as sp

from acvf_design.errors import ParameterError
from acvf_design.frames import ne_to_xy, ned_angle, ned_turn
from acvf_design.program import Param, Program

#: Standard gravity (m/s²) of the bank command.
GRAVITY = 9.80665
FRAMES = ("xy", "ned")
PRECISIONS = ("double", "float")

#: Status bits of the generated code (``status`` return in C, ``"status"`` in Python, an output in CasADi).
STATUS_BITS = {
    "nonfinite_input": 1,
    "nonfinite_output": 2,
    "guard": 4,
    "reseeded": 8,
    "bank_limited": 16,
    "wind": 32,
}
STATUS_TEXT = {
    "nonfinite_input": "an input is NaN or infinite: commands are zero (wings level, course held)",
    "nonfinite_output": "an output came out NaN or infinite: commands are zero (wings level, course held)",
    "guard": "inside a guard region (near a critical point or the evolute): the law holds course, omega = 0",
    "reseeded": "the closest point was reseeded from the global search (w_star jumped from the warm start)",
    "bank_limited": "phi_c was clipped to +-bank_limit",
    "wind": "v_a > 0 but the crosswind |w x c| >= v_a: this course cannot be flown; the crab term is left out",
}
#: Curve outputs carried through, when the guidance program has them.
CURVE_OUTPUTS = ("w_star", "guard", "evolute", "reseeded", "jump")
#: Symbol prefix of the generated C when none is given (``acvf_guidance``, ``acvf_params``, ...).
DEFAULT_PREFIX = "acvf"

_PRIV = "g_"


@dataclass(frozen=True)
class FlightOptions:
    """How the flight-stack code is generated.

    Attributes
    ----------
    frame
        ``"xy"`` (the toolkit's, default) or ``"ned"``.
    precision
        ``"double"`` (default) or ``"float"`` (C only: ``float`` types, ``f``-suffixed libm and literals).
    prefix
        Prefix of every C symbol, of the C file names and of the include guard; ``None`` (default) gives
        ``acvf_guidance``, ``acvf_params``, ... in ``guidance.c``/``guidance.h`` (a prefix ``P`` gives
        ``P_guidance`` in ``P_guidance.c``/``P_guidance.h``).
    bank_limit_deg
        Default bank limit (degrees, a run-time parameter ``bank_limit`` in radians), or ``None`` for none.

    Raises
    ------
    ParameterError
        For an unknown frame or precision, a prefix that is not a C identifier of at most 31
        characters, or a bank limit outside (0, 90) degrees.

    Examples
    --------
    >>> FlightOptions().symbol_prefix, FlightOptions(prefix="px4", frame="ned").symbol_prefix
    ('acvf', 'px4')
    >>> FlightOptions(frame="enu")
    Traceback (most recent call last):
    ...
    acvf_design.errors.ParameterError: frame must be one of xy, ned, got 'enu'
    """

    frame: str = "xy"
    precision: str = "double"
    prefix: str | None = None
    bank_limit_deg: float | None = None

    def __post_init__(self) -> None:
        if self.frame not in FRAMES:
            raise ParameterError(f"frame must be one of {', '.join(FRAMES)}, got {self.frame!r}")
        if self.precision not in PRECISIONS:
            raise ParameterError(f"precision must be one of {', '.join(PRECISIONS)}, got {self.precision!r}")
        if self.prefix is not None and not (isinstance(self.prefix, str) and self.prefix.isidentifier() and self.prefix.isascii() and len(self.prefix) <= 31):
            raise ParameterError(f"prefix must be a C identifier (letters, digits, '_', at most 31), got {self.prefix!r}")
        if self.bank_limit_deg is not None and not (0 < self.bank_limit_deg < 90):
            raise ParameterError(f"bank limit must be in (0, 90) degrees, got {self.bank_limit_deg:g}")

    @property
    def symbol_prefix(self) -> str:
        """The prefix the C symbols get: :attr:`prefix`, or :data:`DEFAULT_PREFIX` when none is given."""
        return DEFAULT_PREFIX if self.prefix is None else self.prefix


def frame_inputs(frame: str) -> tuple[str, str, str, str, str]:
    """Names of (position 1, position 2, course, wind 1, wind 2) in ``frame``."""
    return ("north", "east", "course", "wind_n", "wind_e") if frame == "ned" else ("x", "y", "chi", "wind_x", "wind_y")


def _wrap(angle: sp.Expr) -> sp.Expr:
    return sp.atan2(sp.sin(angle), sp.cos(angle))


def flight_program(program: Program, options: FlightOptions, name: str = "acvf_command") -> Program:
    """The guidance ``program`` in the frame of ``options`` with ω, a_u, the bank command and the status flags.

    The guidance program's step names get the prefix ``g_`` (so ``chi_c`` is the wrapped command in the
    caller's frame); the inputs are the position, course and ground speed in that frame, the curve
    state (``w_prev``) if any, then the airspeed ``v_a`` and the wind.

    Parameters
    ----------
    program
        The toolkit-frame guidance program (:meth:`acvf_design.laws.base.Law.program`), with the inputs
        ``x, y, chi, v_g``.
    options
        The frame and the bank limit (a run-time parameter ``bank_limit`` when one is given).
    name
        The flight program's name (the C entry point ``<prefix>_command``).

    Returns
    -------
    Program
        Outputs ``e, chi_t, chi_d, chi_tilde, chi_c, omega, a_u, phi_c``, then ``bank_limited`` (with a
        bank limit), the curve outputs the program has (:data:`CURVE_OUTPUTS`) and ``flags``.

    Raises
    ------
    ParameterError
        If a bank limit is asked for and the program already has a parameter called ``bank_limit``.

    Examples
    --------
    >>> from acvf_design.geometry import geometry
    >>> from acvf_design.laws import get_law
    >>> from acvf_design.paths import parse_path
    >>> guidance = get_law("proposed").program(geometry(parse_path("0.008*x**2")))
    >>> flight = flight_program(guidance, FlightOptions(frame="ned", bank_limit_deg=30))
    >>> [s.name for s in flight.inputs]
    ['north', 'east', 'course', 'v_g', 'v_a', 'wind_n', 'wind_e']
    >>> flight.outputs[-3:], flight.param_names[-1]
    (('phi_c', 'bank_limited', 'flags'), 'bank_limit')
    """
    real = {s.name: s for s in program.inputs}
    x, y, chi, v_g = (real[n] for n in ("x", "y", "chi", "v_g"))
    n1, n2, nc, nw1, nw2 = frame_inputs(options.frame)
    ned = options.frame == "ned"
    v_a = sp.Symbol("v_a", real=True)
    w1, w2 = sp.Symbol(nw1, real=True), sp.Symbol(nw2, real=True)
    p1, p2, course = (sp.Symbol(n, real=True) for n in (n1, n2, nc)) if ned else (x, y, chi)
    extra_inputs = tuple(s for s in program.inputs if s.name not in ("x", "y", "chi", "v_g"))
    steps: list[tuple[sp.Symbol, sp.Expr]] = []
    if ned:
        x_ned, y_ned = ne_to_xy(p1, p2)
        steps += [(x, x_ned), (y, y_ned), (chi, ned_angle(course, sp.pi))]
    wind_x, wind_y = ne_to_xy(w1, w2) if ned else (w1, w2)
    rename = {s: sp.Symbol(_PRIV + s.name, **s.assumptions0) for s, _ in program.steps}
    steps += [(rename[s], expr.xreplace(rename)) for s, expr in program.steps]
    g = {s.name: rename[s] for s, _ in program.steps}

    def angle(value: sp.Expr) -> sp.Expr:
        return _wrap(ned_angle(value, sp.pi)) if ned else _wrap(value)

    def turn(value: sp.Expr) -> sp.Expr:
        return ned_turn(value) if ned else value

    params = list(program.params)
    names = {p.name for p in params}
    if "omega" in g:
        omega_xy = g["omega"]
    elif "alpha" in names:
        omega_xy = next(p.symbol for p in params if p.name == "alpha") * _wrap(g["chi_c"] - chi)
    else:
        omega_xy = _wrap(g["chi_c"] - chi)
    sym = {n: sp.Symbol(n, real=True) for n in ("e", "chi_t", "chi_d", "chi_tilde", "chi_c", "omega", "a_u")}
    cross, crab, raw, wind_bad = (sp.Symbol(n, real=True) for n in ("cross_wind", "crab_cos", "phi_raw", "wind_bad"))
    phi_c = sp.Symbol("phi_c", real=True)
    steps += [
        (sym["e"], g["e"]),
        (sym["chi_t"], angle(g["chi_t"])),
        (sym["chi_d"], angle(g["chi_d"])),
        (sym["chi_tilde"], turn(g["chi_tilde"])),
        (sym["chi_c"], angle(g["chi_c"])),
        (sym["omega"], turn(omega_xy)),
        (sym["a_u"], v_g * sym["omega"]),
        (cross, wind_x * sp.sin(chi) - wind_y * sp.cos(chi)),
        (wind_bad, sp.Piecewise((sp.Float(1.0), sp.And(v_a > 0, cross**2 >= v_a**2)), (sp.Float(0.0), True))),
        (crab, sp.Piecewise((sp.sqrt(v_a**2 - cross**2) / v_a, sp.And(v_a > 0, wind_bad < sp.Rational(1, 2))), (sp.Float(1.0), True))),
        (raw, sp.atan(sym["a_u"] / (sp.Float(GRAVITY) * crab))),
    ]
    outputs = ["e", "chi_t", "chi_d", "chi_tilde", "chi_c", "omega", "a_u", "phi_c"]
    flags = 32 * wind_bad
    if options.bank_limit_deg is not None:
        limit = Param(
            "bank_limit", math.radians(options.bank_limit_deg), "largest bank command |phi_c|, rad", "--bank-limit", "positive"
        )
        if "bank_limit" in names:
            raise ParameterError("a parameter called bank_limit already exists")
        params.append(limit)
        lim = limit.symbol
        limited = sp.Symbol("bank_limited", real=True)
        steps += [
            (limited, sp.Piecewise((sp.Float(1.0), sp.Abs(raw) > lim), (sp.Float(0.0), True))),
            (phi_c, sp.Min(lim, sp.Max(-lim, raw))),
        ]
        outputs.append("bank_limited")
        flags = flags + 16 * limited
    else:
        steps.append((phi_c, raw))
    for key in CURVE_OUTPUTS:
        if key in g and key in program.outputs:
            out = sp.Symbol(key, real=True)
            steps.append((out, g[key]))
            outputs.append(key)
            if key == "guard":
                flags = flags + 4 * out
            if key == "reseeded":
                flags = flags + 8 * out
    steps.append((sp.Symbol("flags", real=True), flags))
    outputs.append("flags")
    header = program.header + (f"frame: {frame_description(options.frame)}",)
    return Program(
        name=name,
        inputs=(p1, p2, course, v_g, *extra_inputs, v_a, w1, w2),
        params=tuple(params),
        steps=tuple(steps),
        outputs=tuple(outputs),
        header=header,
    ).subset(tuple(outputs))  # drop the steps no output needs (unused temporaries fail -Werror)


def frame_description(frame: str) -> str:
    """One line on the frame of the flight-stack inputs and outputs.

    Parameters
    ----------
    frame
        ``"ned"``; anything else is described as ``"xy"``.

    Returns
    -------
    str
        The units, the sense of the angles and of a positive turn rate, and what the wind is.

    Examples
    --------
    >>> frame_description("ned").split(";")[0]
    'NED: north, east (m)'
    >>> frame_description("xy").split(";")[0]
    'xy: x, y (m)'
    """
    if frame == "ned":
        return (
            "NED: north, east (m); course and angles clockwise from north (rad); wind (wind_n, wind_e) is the velocity "
            "the air moves toward (m/s); path coordinates x = east, y = north; omega > 0 turns clockwise (right)"
        )
    return (
        "xy: x, y (m); course and angles counter-clockwise from +x (rad); wind (wind_x, wind_y) is the velocity the air "
        "moves toward (m/s); omega > 0 turns counter-clockwise (left)"
    )


__all__ = [
    "CURVE_OUTPUTS",
    "DEFAULT_PREFIX",
    "FRAMES",
    "GRAVITY",
    "PRECISIONS",
    "STATUS_BITS",
    "STATUS_TEXT",
    "FlightOptions",
    "flight_program",
    "frame_description",
]
