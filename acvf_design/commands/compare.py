"""``acvf compare``: every law on one of the paper's scenarios, one row each, beside the published numbers."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from acvf_design.commands.options import (
    AircraftOption,
    BandOption,
    BankLimitOption,
    JsonOption,
    RollDelayOption,
    RollRateOption,
    RollTauOption,
    VehicleFileOption,
    check_plot_file,
    emit,
    with_bank,
    with_roll,
    write_plot,
)


def compare(
    scenario: Annotated[
        str,
        typer.Option(
            "--scenario",
            help="Scenario name (table1, parabola1, parabola2, polynomial1, polynomial2; on curves curve_circle, "
            "curve_ellipse_parametric) or a TOML file.",
        ),
    ] = "table1",
    laws: Annotated[
        str | None, typer.Option("--laws", help="Comma-separated laws (default: the scenario's list; see `acvf laws`).")
    ] = None,
    duration: Annotated[float | None, typer.Option("--duration", help="Override the scenario's horizon (s).")] = None,
    dt: Annotated[float | None, typer.Option("--dt", help="Override the RK4 step (s).")] = None,
    workers: Annotated[
        int, typer.Option("--workers", help="Processes to fly the laws in (at most one per law and two per core; 1: here).")
    ] = 1,
    plot: Annotated[Path | None, typer.Option("--plot", help="Write the four-panel figure of every run (PNG or SVG) here.")] = None,
    bank_limit: BankLimitOption = None,
    roll_tau: RollTauOption = 0.0,
    roll_rate_limit: RollRateOption = None,
    roll_delay: RollDelayOption = 0.0,
    vehicle: VehicleFileOption = None,
    aircraft: AircraftOption = None,
    band: BandOption = 0.2,
    as_json: JsonOption = False,
) -> None:
    """Fly every law on a scenario and print settling time, effort, peak a_u and final error per law."""
    import dataclasses
    import sys

    from tqdm import tqdm

    from acvf_design.analysis.compare import compare as run_compare
    from acvf_design.errors import ParameterError
    from acvf_design.laws import get_law
    from acvf_design.sim.scenarios import load_scenario

    plot = check_plot_file(plot)
    scen = with_bank(load_scenario(scenario), bank_limit, roll_tau)
    scen = dataclasses.replace(scen, model=with_roll(scen.model, roll_rate_limit, roll_delay, vehicle, aircraft))
    names = [name.strip() for name in laws.split(",")] if laws is not None else list(scen.laws)
    if any(not name for name in names):
        raise ParameterError(f"--laws needs comma-separated law names, got {laws!r}")
    names = [get_law(name).name for name in names]  # any case: L1 is l1
    if workers < 1:
        raise ParameterError(f"--workers must be at least 1, got {workers}")
    bar = tqdm(total=len(names), desc=f"compare {scen.name}", unit="law", file=sys.stderr, disable=as_json or not sys.stderr.isatty())
    try:
        # histories only for the figure: without --plot every law's metrics come from the compiled kernel
        result = run_compare(
            scen,
            names,
            duration=duration,
            dt=dt,
            workers=workers,
            progress=lambda _name: bar.update(1),
            histories=plot is not None,
            band=band,
        )
    finally:
        bar.close()
    if plot is not None:
        import matplotlib

        matplotlib.use("Agg")  # the command line only writes the figure to a file
        write_plot(result.plot(), plot)
    emit(result.to_dict(), as_json, result.table())


def register(app: typer.Typer) -> None:
    """Add ``acvf compare`` to ``app``.

    Parameters
    ----------
    app
        The typer app; :data:`acvf_design.commands.cli.COMMANDS` lists the modules whose commands it has.

    Examples
    --------
    >>> app = typer.Typer()
    >>> register(app)
    >>> [command.callback.__name__ for command in app.registered_commands]
    ['compare']
    """
    app.command()(compare)


__all__ = ["register"]
