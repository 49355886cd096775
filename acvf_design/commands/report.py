"""``acvf report``: the comparison report -- one HTML page with its figures, ``results.json`` and ``summary.md``."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated, Any

import typer

from acvf_design.commands.options import START, WIND, Direction, JsonOption, emit, format_numbers, value_of


def report(
    out: Annotated[Path, typer.Option("--out", help="Folder to write index.html, figures/, code/, results.json and summary.md.")] = Path(
        "report"
    ),
    path: Annotated[
        str | None,
        typer.Option(
            "--path",
            help='Build the report for your own path instead of the paper\'s scenarios: y = f(x), e.g. "0.01*x**2", or a curve '
            '"implicit: x**2 + y**2 - 2500" (see --direction).',
        ),
    ] = None,
    start: Annotated[
        tuple[float, float, float] | None,
        typer.Option(
            "--start",
            metavar="X Y CHI_DEG",
            help=f"With --path: start position (m) and course (deg), or X,Y,CHI_DEG (default {format_numbers(START)}).",
        ),
    ] = None,
    airspeed: Annotated[float | None, typer.Option("--airspeed", help="With --path: airspeed v_a in m/s (default 10).")] = None,
    wind: Annotated[
        tuple[float, float] | None,
        typer.Option(
            "--wind",
            metavar="SPEED DIR_DEG",
            help=f"With --path: wind m/s and the direction the air moves toward (deg), or SPEED,DIR_DEG (default {format_numbers(WIND)}).",
        ),
    ] = None,
    duration: Annotated[
        float | None, typer.Option("--duration", help="With --path: simulated time in s (default 30; 6 with --quick).")
    ] = None,
    direction: Annotated[
        Direction | None,
        typer.Option(
            "--direction", case_sensitive=False, help="With --path of an implicit or parametric curve: its rotation sense (default ccw)."
        ),
    ] = None,
    quick: Annotated[bool, typer.Option("--quick", help="Short horizons and small samples (for tests and a first look).")] = False,
    jobs: Annotated[
        int | None,
        typer.Option(
            "--jobs", help="Sections built at once in worker processes (default: one per CPU, at most two per CPU; 1: one after another)."
        ),
    ] = None,
    as_json: JsonOption = False,
) -> None:
    """Run the studies and write the comparison report (Reproduction, Baselines, Optimality gap, Stability, General curves,
    Generated code, Provenance).

    Without --path it covers the paper's scenarios; with --path, every law, the OCP bound,
    the verification and the generated code for your path. Bad input is refused before anything is written.
    """
    from acvf_design.report import build_report, check_out
    from acvf_design.report.config import ReportOptions

    user = None
    direction = value_of(direction)
    if path is None:
        given = [
            name
            for name, value in (
                ("--start", start),
                ("--airspeed", airspeed),
                ("--wind", wind),
                ("--duration", duration),
                ("--direction", direction),
            )
            if value is not None
        ]
        if given:
            from acvf_design.errors import ParameterError

            raise ParameterError(f"{', '.join(given)} only apply with --path (the paper's scenarios carry their own)")
    else:
        user = _user_case(path, start, airspeed, wind, duration, quick, direction)
    if jobs is not None and jobs < 1:
        from acvf_design.errors import ParameterError

        raise ParameterError(f"--jobs must be at least 1, got {jobs}")
    check_out(out)
    options = ReportOptions(
        out=out,
        quick=quick,
        user=user,
        command=["acvf", *sys.argv[1:]] if sys.argv[1:2] == ["report"] else ["acvf", "report"],
        jobs=jobs,
    )
    outcome = build_report(options, progress=not as_json)
    payload = outcome.to_dict()
    lines = [f"wrote {outcome.index} (and results.json, summary.md, figures/, code/) in {outcome.elapsed_s:.1f} s"]
    for part in outcome.failed_parts:
        lines.append(f"  {part['section']}: {part['part']} failed: {part['reason']}")
    emit(payload, as_json, "\n".join(lines))
    if outcome.failed_parts:
        typer.echo(f"acvf: {len(outcome.failed_parts)} part(s) of the report failed (marked in the page)", err=True)
        raise typer.Exit(1)


def _user_case(
    path: str,
    start: tuple[float, float, float] | None,
    airspeed: float | None,
    wind: tuple[float, float] | None,
    duration: float | None,
    quick: bool,
    direction: str | None,
) -> Any:
    """The checked :class:`~acvf_design.report.config.UserCase`: path parsed, start on its domain, wind below airspeed, positive horizon."""
    import numpy as np

    from acvf_design.commands.options import parse_start, parse_wind
    from acvf_design.errors import PathDomainError
    from acvf_design.paths import parse_path
    from acvf_design.report.config import DEFAULT, QUICK, UserCase, check_duration
    from acvf_design.sim.model import Model

    spec = parse_path(path, direction=direction)
    x0, y0, chi0 = parse_start(start if start is not None else START)
    speed, wind_direction = parse_wind(wind if wind is not None else WIND)
    model = Model.from_degrees(airspeed if airspeed is not None else 10.0, speed, wind_direction)
    horizon = check_duration(duration) if duration is not None else (QUICK if quick else DEFAULT).user_duration_s
    try:
        spec.check_start(np.array([x0], dtype=float))
    except PathDomainError as exc:
        raise PathDomainError(f"the start x = {x0:g} m is outside the path's domain: {exc}") from None
    return UserCase(path=path, start=(x0, y0, chi0), model=model, duration=horizon, direction=direction, parsed=spec)


def register(app: typer.Typer) -> None:
    """Add ``acvf report`` to ``app``.

    Parameters
    ----------
    app
        The typer app; :data:`acvf_design.commands.cli.COMMANDS` lists the modules whose commands it has.

    Examples
    --------
    >>> app = typer.Typer()
    >>> register(app)
    >>> [command.callback.__name__ for command in app.registered_commands]
    ['report']
    """
    app.command()(report)


__all__ = ["register"]
