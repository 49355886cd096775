"""The options the commands share, declared once, and what their values parse to.

Numbers that belong together are typer tuples: ``--start X Y CHI_DEG``, ``--wind SPEED DIR_DEG``,
``--box XMIN XMAX EMIN EMAX``. Each also takes its numbers as one comma-separated word
(``--start=-100,-20,90``, ``--start -100,-20,90``): :class:`NumberListCommand`, the class of every command,
rewrites that form into separate words before click reads them. Choices (``--law``, ``--direction``, ...)
are enums, matched case-insensitively, so ``--help`` lists them; the law names come from the registry.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from enum import Enum
from pathlib import Path
from typing import Annotated, Any

import typer
from typer.core import TyperCommand

from acvf_design.errors import ParameterError
from acvf_design.laws import law_names


class Choice(str, Enum):
    """A value from a fixed set: a ``str`` equal to its value, printed as its value.

    The base of the commands' option enums (:class:`Direction`, :data:`LawName`, ...), so that typer
    lists the values in ``--help`` and a member formats as the plain value in messages.

    Parameters
    ----------
    value : str
        The value of a member: ``Direction("cw")`` is ``Direction.cw``.
    names, module, qualname, type, start, boundary
        :class:`enum.Enum`'s functional API, which makes a new set of choices from this class (as
        :data:`LawName` is made, its members read from the law registry); a set with members cannot be extended.

    Raises
    ------
    ValueError
        ``value`` is not one of the set's values.

    Examples
    --------
    >>> Direction("cw") == "cw", f"{Direction.cw}", str(Direction.cw)
    (True, 'cw', 'cw')
    """

    __str__ = str.__str__
    __format__ = str.__format__


#: ``--law``: every registered law (``acvf laws`` lists them with their parameters).
LawName = Choice("LawName", [(name, name) for name in law_names()], module=__name__, qualname="LawName")  # type: ignore[misc]
LawName.__doc__ = """The ``--law`` choices: one member per registered law, named and valued by the law's name.

Parameters
----------
value : str
    A law name (:func:`acvf_design.laws.law_names`).
names, module, qualname, type, start, boundary
    :class:`enum.Enum`'s functional API (see :class:`Choice`); a set with members cannot be extended.

Raises
------
ValueError
    ``value`` is not a registered law.

Examples
--------
>>> LawName("proposed"), f"{LawName.proposed}"
(<LawName.proposed: 'proposed'>, 'proposed')
>>> "proposed" in [law.value for law in LawName]
True
"""
#: The law every command flies unless told otherwise: the paper's.
PROPOSED = LawName("proposed")


class Direction(Choice):
    """The rotation sense an implicit or parametric curve is flown in: counter-clockwise or clockwise.

    Parameters
    ----------
    value : str
        ``"ccw"`` or ``"cw"``.
    names, module, qualname, type, start, boundary
        :class:`enum.Enum`'s functional API (see :class:`Choice`); a set with members cannot be extended.

    Raises
    ------
    ValueError
        ``value`` is neither.

    Examples
    --------
    >>> Direction("ccw"), [d.value for d in Direction]
    (<Direction.ccw: 'ccw'>, ['ccw', 'cw'])
    """

    ccw = "ccw"
    cw = "cw"


def value_of(choice: Enum | None) -> Any:
    """The plain value of an option's enum member (``None`` for an option not given).

    Parameters
    ----------
    choice
        The member typer passed, or ``None``.

    Returns
    -------
    str or None
        ``choice.value``, a plain ``str`` the library takes (and that pickles without this module).

    Examples
    --------
    >>> value_of(Direction.cw), value_of(None)
    ('cw', None)
    >>> type(value_of(LawName("proposed")))
    <class 'str'>
    """
    return None if choice is None else choice.value


#: The default start (x m, y m, course deg) and wind (m/s, deg toward) of the commands: Table I's.
START: tuple[float, float, float] = (-100.0, -20.0, 90.0)
WIND: tuple[float, float] = (5.0, 30.0)

JsonOption = Annotated[bool, typer.Option("--json", help="Print one JSON object on stdout instead of text (an error too: {error, kind}).")]
PathOption = Annotated[
    str,
    typer.Option(
        "--path",
        help='Path y = f(x), e.g. "10*sin(0.05*x)"; or a curve "implicit: x**2 + y**2 - 2500" or '
        '"parametric: 80*cos(t), 40*sin(t); t in [0, 2*pi]".',
    ),
]
DirectionOption = Annotated[
    Direction | None,
    typer.Option(
        "--direction",
        case_sensitive=False,
        help="The rotation sense an implicit or parametric curve is flown in (default ccw; explicit paths are always flown toward +x).",
    ),
]
StartOption = Annotated[
    tuple[float, float, float],
    typer.Option("--start", metavar="X Y CHI_DEG", help="Start position (m) and course (deg, CCW from +x); or X,Y,CHI_DEG."),
]
AirspeedOption = Annotated[float, typer.Option("--airspeed", help="Airspeed v_a (m/s).")]
WindOption = Annotated[
    tuple[float, float],
    typer.Option(
        "--wind",
        metavar="SPEED DIR_DEG",
        help="Steady wind: m/s, and the direction the air moves toward (deg from +x, CCW); or SPEED,DIR_DEG.",
    ),
]
LawOption = Annotated[LawName, typer.Option("--law", case_sensitive=False, help="Guidance law (its parameters: `acvf laws`).")]
ParamOption = Annotated[
    list[str] | None,
    typer.Option(
        "--param",
        metavar="NAME=VALUE",
        help="A law parameter, e.g. --param k=0.12 --param eta=1 (repeatable; names and defaults: `acvf laws`); default the law's.",
    ),
]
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
RollRateOption = Annotated[
    float | None,
    typer.Option("--roll-rate-limit", help="Largest roll rate |φ̇| of the lag (deg/s); needs --roll-tau; default none."),
]
RollDelayOption = Annotated[
    float,
    typer.Option("--roll-delay", help="Transport delay of the bank command (s, first-order Padé); needs --roll-tau; default 0."),
]
VehicleFileOption = Annotated[
    Path | None,
    typer.Option("--model", help="Take the roll dynamics from this file: the JSON `acvf identify --json` prints."),
]
AircraftOption = Annotated[
    str | None,
    typer.Option(
        "--aircraft",
        help="Take the roll dynamics identified on this JSBSim aircraft (a bundled name or a folder) at --airspeed "
        "(`acvf identify`; cached after the first time).",
    ),
]
BandOption = Annotated[
    float, typer.Option("--band", help="Half-width of the settling band (m); default 0.2, the paper's (with a roll lag try 1).")
]

#: Options that take a fixed list of numbers (the same in every command), by the names of the numbers.
NUMBER_OPTIONS: dict[str, tuple[str, ...]] = {
    "--start": ("X", "Y", "CHI_DEG"),
    "--wind": ("SPEED", "DIR_DEG"),
    "--box": ("XMIN", "XMAX", "EMIN", "EMAX"),
    "--box-course": ("CHIMIN_DEG", "CHIMAX_DEG"),
}
#: ``--box``'s comma form has always taken the course range as its 5th and 6th numbers: they go to ``--box-course``.
_CONTINUED = {"--box": "--box-course"}
#: What an error message adds about an option's numbers.
_NOTES = {"--box": "; on a curve YMIN YMAX in place of EMIN EMAX"}


def number_words(args: list[str], takes: dict[str, int]) -> list[str]:
    """``args`` with each comma form of a :data:`NUMBER_OPTIONS` option split into separate words.

    An option that takes its numbers as one word (``nargs`` 1: ``acvf tune``'s repeatable ``--start``)
    gets the separate words joined instead, so every command takes both forms.

    Parameters
    ----------
    args
        The command's arguments (after its name).
    takes
        How many words each option of the command reads (0 for a flag), by every name it has.

    Returns
    -------
    list of str
        The arguments as click is to read them; everything after ``--`` is left as it is.

    Raises
    ------
    ParameterError
        For a comma form with the wrong count of numbers, or a joined option short of numbers.

    Examples
    --------
    >>> number_words(["--start=-100,-20,90", "--wind", "5,30", "--json"], {"--start": 3, "--wind": 2, "--json": 0})
    ['--start', '-100', '-20', '90', '--wind', '5', '30', '--json']
    >>> number_words(["--start", "-100", "-20", "90"], {"--start": 1})
    ['--start', '-100,-20,90']
    >>> number_words(["--box=-1,1,-2,2,0,90"], {"--box": 4, "--box-course": 2})
    ['--box', '-1', '1', '-2', '2', '--box-course', '0', '90']
    >>> number_words(["--start", "-100", "-20", "--json"], {"--start": 3, "--json": 0})
    Traceback (most recent call last):
    ...
    acvf_design.errors.ParameterError: --start needs 3 numbers X Y CHI_DEG (or X,Y,CHI_DEG), got '-100 -20 --json'
    """
    out: list[str] = []
    i = 0
    while i < len(args):
        word = args[i]
        i += 1
        if word == "--":
            return out + [word, *args[i:]]
        name, eq, inline = word.partition("=") if word.startswith("--") else (word, "", "")
        nargs = takes.get(name, 0)
        if nargs == 0:
            out.append(word)
            continue
        first = inline if eq else (args[i] if i < len(args) else None)
        names = NUMBER_OPTIONS.get(name)
        if names is None or first is None:
            # any other option: its values are copied as they are, never read as options
            more = nargs - 1 if eq else nargs
            out += [word, *args[i : i + more]]
            i += more
            continue
        count = len(names)
        more_names = "".join(f",{n}" for n in NUMBER_OPTIONS.get(_CONTINUED.get(name, ""), ()))
        comma_form = ",".join(names) + (f"[{more_names}]" if more_names else "")
        usage = f"{name} needs {count} numbers {' '.join(names)} (or {comma_form})"
        if "," in first:
            i += 0 if eq else 1
            parts = [part.strip() for part in first.split(",")]
            if nargs == 1:
                out += [name, first]
            elif len(parts) == count:
                out += [name, *parts]
            elif name in _CONTINUED and len(parts) == count + len(NUMBER_OPTIONS[_CONTINUED[name]]):
                out += [name, *parts[:count], _CONTINUED[name], *parts[count:]]
            else:
                raise ParameterError(f"{usage}, got {first!r}{_NOTES.get(name, '')}")
            continue
        more = count - 1 if eq else count
        words = ([inline] if eq else []) + args[i : i + more]
        i += more
        if len(words) < count or any(w.startswith("--") for w in words):  # short of numbers: say so, not "not a number"
            raise ParameterError(f"{usage}, got {' '.join(words)!r}{_NOTES.get(name, '')}")
        if nargs == 1:
            out += [name, ",".join(words)]
        else:
            out += [word, *args[i - more : i]]
    return out


class NumberListCommand(TyperCommand):
    """A typer command that also takes the comma form of its number options (:func:`number_words`).

    :mod:`acvf_design.commands.cli` makes it the class of every ``acvf`` command: ``--start=-100,-20,90``
    and ``--start -100,-20,90`` are read as ``--start -100 -20 90``.

    Parameters
    ----------
    name, context_settings, callback, params, help, epilog, short_help, options_metavar, add_help_option, no_args_is_help, hidden, deprecated, rich_markup_mode, rich_help_panel
        Those of :class:`typer.core.TyperCommand` (typer passes them from ``app.command(...)``).

    Examples
    --------
    >>> app = typer.Typer()
    >>> @app.command(cls=NumberListCommand)
    ... def go(start: StartOption = START) -> None:
    ...     print(start)
    >>> command = typer.main.get_command(app)
    >>> command.main(["--start=-100,-20,90"], standalone_mode=False)
    (-100.0, -20.0, 90.0)
    >>> command.main(["--start", "1", "2", "3"], standalone_mode=False)
    (1.0, 2.0, 3.0)
    """

    def parse_args(self, ctx: Any, args: list[str]) -> list[str]:
        """Rewrite the comma forms, then parse as typer does.

        Parameters
        ----------
        ctx
            The click context.
        args
            The command's arguments.

        Returns
        -------
        list of str
            What click leaves unparsed.
        """
        takes: dict[str, int] = {}
        for param in self.get_params(ctx):
            if getattr(param, "param_type_name", "") != "option":
                continue
            flag = getattr(param, "is_flag", False) or getattr(param, "count", False)
            for opt in [*param.opts, *param.secondary_opts]:
                takes[opt] = 0 if flag else param.nargs
        return super().parse_args(ctx, number_words(list(args), takes))


def parse_numbers(text: str, count: int, what: str) -> tuple[float, ...]:
    """``"a,b,c"`` as ``count`` finite floats.

    Parameters
    ----------
    text
        The comma-separated numbers.
    count
        How many there must be.
    what
        The option and its form, for the error message.

    Returns
    -------
    tuple of float
        The numbers.

    Raises
    ------
    ParameterError
        For another count, a word that is not a number, or a number that is not finite.

    Examples
    --------
    >>> parse_numbers("1, -2.5", 2, "--bounds k=LOW:HIGH")
    (1.0, -2.5)
    """
    parts = [p.strip() for p in text.split(",")]
    if len(parts) != count:
        raise ParameterError(f"{what} needs {count} comma-separated numbers, got {text!r}")
    try:
        values = tuple(float(p) for p in parts)
    except ValueError:
        raise ParameterError(f"{what} needs {count} comma-separated numbers, got {text!r}") from None
    return finite(values, what, text)


def finite(values: Sequence[float], what: str, given: object) -> tuple[float, ...]:
    """``values`` as floats, refused when any is NaN or infinite (typer's float takes ``nan`` and ``inf``).

    Parameters
    ----------
    values
        The numbers.
    what
        The option, for the error message.
    given
        What the user wrote, for the error message.

    Returns
    -------
    tuple of float
        The numbers.

    Raises
    ------
    ParameterError
        When a number is not finite.

    Examples
    --------
    >>> finite((1, 2), "--wind", (1, 2))
    (1.0, 2.0)
    """
    out = tuple(float(v) for v in values)
    if not all(math.isfinite(v) for v in out):
        shown = given if isinstance(given, str) else " ".join(f"{v:g}" for v in out)
        raise ParameterError(f"{what} must be finite, got {shown!r}")
    return out


def format_numbers(values: Sequence[float]) -> str:
    """Numbers as their comma form, for text output.

    Parameters
    ----------
    values
        The numbers.

    Returns
    -------
    str
        ``"-100,-20,90"``.

    Examples
    --------
    >>> format_numbers((-100.0, -20.0, 90.0))
    '-100,-20,90'
    """
    return ",".join(f"{v:g}" for v in values)


def parse_start(start: str | Sequence[float]) -> tuple[float, float, float]:
    """``--start``'s numbers as ``(x, y, chi)``, chi in radians.

    Parameters
    ----------
    start
        ``(X, Y, CHI_DEG)`` as typer gives it, or the comma form ``"X,Y,CHI_DEG"`` (``acvf tune``'s list).

    Returns
    -------
    tuple of float
        ``(x, y, chi)`` in m, m and radians.

    Raises
    ------
    ParameterError
        For a number that is not finite, or X or Y beyond ±1e7 m (:data:`~acvf_design.sim.limits.MAX_BOX_M`).

    Examples
    --------
    >>> parse_start((-100.0, -20.0, 90.0))
    (-100.0, -20.0, 1.5707963267948966)
    >>> parse_start("-100,-20,90")
    (-100.0, -20.0, 1.5707963267948966)
    """
    from acvf_design.sim.limits import MAX_BOX_M

    if isinstance(start, str):
        x, y, chi_deg = parse_numbers(start, 3, "--start X,Y,CHI_DEG")
    else:
        x, y, chi_deg = finite(start, "--start", start)
    for name, value in (("X", x), ("Y", y)):
        if abs(value) > MAX_BOX_M:
            raise ParameterError(f"--start {name} = {value:g} m is beyond ±{MAX_BOX_M:g} m, the largest coordinate a run takes")
    return x, y, math.radians(chi_deg)


def parse_wind(wind: str | Sequence[float]) -> tuple[float, float]:
    """``--wind``'s numbers as ``(speed, direction in degrees)``.

    Parameters
    ----------
    wind
        ``(SPEED, DIR_DEG)`` as typer gives it, or the comma form ``"SPEED,DIR_DEG"``.

    Returns
    -------
    tuple of float
        Speed (m/s) and the direction the air moves toward (deg).

    Raises
    ------
    ParameterError
        For a number that is not finite or a negative speed.

    Examples
    --------
    >>> parse_wind((5.0, 30.0)), parse_wind("5,30")
    ((5.0, 30.0), (5.0, 30.0))
    """
    if isinstance(wind, str):
        speed, direction = parse_numbers(wind, 2, "--wind SPEED,DIR_DEG")
    else:
        speed, direction = finite(wind, "--wind", wind)
    if speed < 0:
        raise ParameterError(f"wind speed must be non-negative, got {speed:g} m/s")
    return speed, direction


def gather_params(law_param_names: Sequence[str], items: list[str] | None) -> dict[str, float]:
    """Law parameters from ``--param NAME=VALUE``.

    Parameters
    ----------
    law_param_names
        The parameters the law takes.
    items
        The ``--param`` words.

    Returns
    -------
    dict
        ``{name: value}`` for the parameters given.

    Raises
    ------
    ParameterError
        For a word without ``=``, a name the law does not take, or a value that is not a number.

    Examples
    --------
    >>> gather_params(("k", "eta", "eps"), ["k=0.12", "eta = 1"])
    {'k': 0.12, 'eta': 1.0}
    """
    params: dict[str, float] = {}
    for item in items or []:
        name, sep, value = item.partition("=")
        name = name.strip()
        if not sep or not name:
            raise ParameterError(f"--param needs NAME=VALUE, got {item!r}")
        if name not in law_param_names:
            raise ParameterError(f"this law has no parameter {name!r}; it takes {', '.join(law_param_names)}")
        try:
            params[name] = float(value)
        except ValueError:
            raise ParameterError(f"--param {name} needs a number, got {value.strip()!r}") from None
    return params


def with_bank(scenario: Any, bank_limit: float | None = None, roll_tau: float = 0.0) -> Any:
    """``scenario`` with the command line's bank limit and roll lag.

    Parameters
    ----------
    scenario
        A :class:`~acvf_design.sim.scenarios.Scenario`.
    bank_limit
        ``--bank-limit`` (deg), or ``None`` for none.
    roll_tau
        ``--roll-tau`` (s).

    Returns
    -------
    Scenario
        ``scenario`` itself when neither is given, else a copy with its model's bank limit (rad) and roll lag.

    Examples
    --------
    >>> from acvf_design.sim.scenarios import load_scenario
    >>> round(with_bank(load_scenario("table1"), 30.0).model.bank_limit, 4)
    0.5236
    """
    import dataclasses

    if bank_limit is None and roll_tau == 0.0:
        return scenario
    model = scenario.model
    bank = None if bank_limit is None else math.radians(bank_limit)
    return dataclasses.replace(
        scenario, model=type(model)(model.airspeed, model.wind_speed, model.wind_direction, model.a_max, bank, roll_tau)
    )


def with_roll(
    model: Any,
    roll_rate_limit: float | None = None,
    roll_delay: float = 0.0,
    model_file: Path | None = None,
    aircraft: str | None = None,
) -> Any:
    """``model`` with the command line's roll dynamics: ``--roll-rate-limit``/``--roll-delay``, or an identified model.

    ``--model FILE`` reads the roll dynamics identify wrote; ``--aircraft NAME`` identifies them on that
    airframe at the model's airspeed (cached). Either replaces ``--roll-tau`` and the other roll options,
    so giving both is refused.

    Parameters
    ----------
    model
        The :class:`~acvf_design.sim.model.Model` built from the other options (its ``roll_tau`` from ``--roll-tau``).
    roll_rate_limit
        ``--roll-rate-limit`` (deg/s), or ``None``.
    roll_delay
        ``--roll-delay`` (s).
    model_file
        ``--model``: identify's JSON, or ``None``.
    aircraft
        ``--aircraft``: a bundled JSBSim aircraft or a folder, or ``None``.

    Returns
    -------
    Model
        The model with its roll dynamics set.

    Raises
    ------
    ParameterError
        For ``--model`` with ``--aircraft``, either with a ``--roll-*`` option, or values :class:`Model` refuses.

    Examples
    --------
    >>> from acvf_design.sim.model import Model
    >>> with_roll(Model(roll_tau=0.4), roll_rate_limit=90.0).roll_rate_limit  # rad/s
    1.5707963267948966
    >>> with_roll(Model(), roll_delay=0.1)
    Traceback (most recent call last):
    ...
    acvf_design.errors.ParameterError: a roll rate limit or a roll delay needs a roll time constant (roll_tau > 0): the bank is a state only with a lag
    """
    import dataclasses

    from acvf_design.errors import ParameterError

    given = model.roll_tau > 0 or roll_rate_limit is not None or roll_delay != 0.0
    if model_file is not None and aircraft is not None:
        raise ParameterError("give --model FILE or --aircraft NAME, not both: each sets the roll dynamics")
    if (model_file is not None or aircraft is not None) and given:
        option = "--model" if model_file is not None else "--aircraft"
        raise ParameterError(f"{option} sets the roll dynamics: leave out --roll-tau, --roll-rate-limit and --roll-delay")
    if model_file is not None:
        from acvf_design.sixdof.identification import load_identification

        return load_identification(model_file).apply(model)
    if aircraft is not None:
        from acvf_design.sixdof.identification import identify

        bank = 30.0 if model.bank_limit is None else math.degrees(model.bank_limit)
        return identify(aircraft, model.airspeed, bank_limit_deg=bank).apply(model)
    rate = None if roll_rate_limit is None else math.radians(roll_rate_limit)
    return dataclasses.replace(model, roll_rate_limit=rate, roll_delay=roll_delay)


#: Whether this process's command has printed its JSON object (then an error that follows prints no second one).
_printed_json = False


def emit(payload: dict[str, Any], as_json: bool, text: str) -> None:
    """Print ``payload`` as one JSON object (NaN refused), or ``text`` for people.

    Parameters
    ----------
    payload
        The JSON-ready result.
    as_json
        ``--json``.
    text
        The result for people.

    Examples
    --------
    >>> emit({"a": 1}, True, "a is 1")
    {
      "a": 1
    }
    >>> emit({"a": 1}, False, "a is 1")
    a is 1
    """
    global _printed_json
    if as_json:
        typer.echo(json.dumps(payload, indent=2, allow_nan=False))
        _printed_json = True
    else:
        typer.echo(text)


def take_printed_json() -> bool:
    """Whether :func:`emit` printed a JSON object since the last call (and forget it).

    Returns
    -------
    bool
        ``True`` when the running command has already printed its JSON object.

    Examples
    --------
    >>> _ = take_printed_json(); take_printed_json()
    False
    """
    global _printed_json
    printed, _printed_json = _printed_json, False
    return printed


#: Figure formats ``--plot`` writes (by suffix; none means PNG).
PLOT_FORMATS = ("png", "svg", "pdf", "jpg", "jpeg", "webp", "tif", "tiff", "eps", "ps")


def check_plot_file(path: Path | None, option: str = "--plot") -> Path | None:
    """``path`` checked as a figure file to write, before any work is done.

    Parameters
    ----------
    path
        The figure's file name (its suffix names the format; none means PNG), or ``None``.
    option
        The option's name, for the error message.

    Returns
    -------
    pathlib.Path or None
        ``path`` as a :class:`~pathlib.Path`.

    Raises
    ------
    ParameterError
        For a folder, an unknown format, a parent that is a file, or a folder that cannot be written
        (:func:`acvf_design.workload.check_output_file`).

    Examples
    --------
    >>> check_plot_file(None) is None
    True
    >>> check_plot_file(Path("run.gif"))
    Traceback (most recent call last):
    ...
    acvf_design.errors.ParameterError: --plot run.gif: unknown figure format '.gif'; use one of .png, .svg, .pdf, .jpg, .jpeg, .webp, .tif, .tiff, .eps, .ps
    """
    if path is None:
        return None
    from acvf_design.workload import check_output_file

    path = Path(path)
    if path.is_dir() or str(path).endswith(("/", "\\")):
        raise ParameterError(f"{option} {path} is a folder; give a file name such as {path / 'run.png'}")
    suffix = path.suffix.lstrip(".").lower()
    if suffix and suffix not in PLOT_FORMATS:
        raise ParameterError(f"{option} {path}: unknown figure format '.{suffix}'; use one of {', '.join('.' + f for f in PLOT_FORMATS)}")
    check_output_file(path, option)
    return path


def write_plot(figure: object, path: Path, option: str = "--plot") -> None:
    """Write ``figure`` to ``path`` atomically.

    Parameters
    ----------
    figure
        A matplotlib figure.
    path
        The file (checked by :func:`check_plot_file`).
    option
        The option's name, for the error message.

    Raises
    ------
    ParameterError
        When the file system refuses the write.

    Examples
    --------
    >>> import matplotlib, tempfile
    >>> matplotlib.use("Agg")
    >>> from matplotlib.figure import Figure
    >>> with tempfile.TemporaryDirectory() as folder:
    ...     write_plot(Figure(), Path(folder) / "empty.svg")
    ...     (Path(folder) / "empty.svg").stat().st_size > 0
    True
    """
    from acvf_design.sim.plotting import save_figure

    try:
        save_figure(figure, path)
    except OSError as exc:
        raise ParameterError(f"cannot write {option} {path}: {exc.strerror or exc}") from None


__all__ = [
    "NUMBER_OPTIONS",
    "PLOT_FORMATS",
    "PROPOSED",
    "START",
    "WIND",
    "AirspeedOption",
    "AmaxOption",
    "BankLimitOption",
    "Choice",
    "Direction",
    "DirectionOption",
    "DurationOption",
    "JsonOption",
    "LawName",
    "LawOption",
    "NumberListCommand",
    "ParamOption",
    "PathOption",
    "RollTauOption",
    "RollRateOption",
    "RollDelayOption",
    "VehicleFileOption",
    "AircraftOption",
    "BandOption",
    "with_roll",
    "StartOption",
    "StepOption",
    "WindOption",
    "check_plot_file",
    "emit",
    "format_numbers",
    "gather_params",
    "number_words",
    "parse_numbers",
    "parse_start",
    "parse_wind",
    "take_printed_json",
    "value_of",
    "with_bank",
    "write_plot",
]
