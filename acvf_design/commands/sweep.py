"""``acvf sweep``: a resumable parameter sweep from a TOML config into an SQLite store, locally or on Dask."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from acvf_design.commands.options import JsonOption, emit


def sweep(
    config: Annotated[Path | None, typer.Argument(help="Sweep configuration (TOML); see --example.")] = None,
    store: Annotated[Path | None, typer.Option("--store", help="SQLite store of the results (created if missing; reruns resume).")] = None,
    example: Annotated[bool, typer.Option("--example", help="Print a valid example configuration (216 cases) and exit.")] = False,
    scheduler: Annotated[
        str | None,
        typer.Option("--scheduler", help="Run on a dask.distributed scheduler, e.g. tcp://127.0.0.1:8786 (default: local processes)."),
    ] = None,
    workers: Annotated[
        int | None,
        typer.Option(
            "--workers",
            help="Local worker processes (0: run in this process). Default: in this process when every compute runs on the "
            "compiled kernels (metrics, verify method = 'sample': they use every core), else 2.",
        ),
    ] = None,
    connect_timeout: Annotated[float, typer.Option("--connect-timeout", help="Seconds to wait for the Dask scheduler.")] = 30.0,
    export: Annotated[
        Path | None,
        typer.Option("--export", help="After the run, write this config's stored cases to FILE.csv or FILE.parquet (one row per case)."),
    ] = None,
    dry_run: Annotated[
        bool, typer.Option("--dry-run", help="Plan only: count the cases and those already stored; compute nothing.")
    ] = False,
    max_cases: Annotated[
        int | None,
        typer.Option("--max-cases", help="Refuse designs with more cases than this (default: the config's max_cases, else 200,000)."),
    ] = None,
    wait: Annotated[
        bool,
        typer.Option(
            "--wait/--no-wait",
            help="When another run sharing the store has claimed some cases: wait until it stores them (default), or leave them to it.",
        ),
    ] = True,
    vehicle: Annotated[
        Path | None,
        typer.Option(
            "--model",
            help="Every case flies the roll dynamics of this file (the JSON `acvf identify --json` prints), in place of the "
            "config's roll_tau_s, roll_rate_limit_deg_s and roll_delay_s.",
        ),
    ] = None,
    band: Annotated[
        float | None,
        typer.Option("--band", help="Settling band half-width (m) of every case, in place of the config's [simulation] band (default 0.2)."),
    ] = None,
    as_json: JsonOption = False,
) -> None:
    """Run every case of CONFIG that is not yet in the store: plan -> run -> store.

    Each case (a combination of path, law, gains, wind, airspeed and initial-condition set) is keyed
    by a hash of its parameters and written to the SQLite store (WAL) in its own transaction as soon as
    it finishes, so an interrupted or killed sweep loses only the cases in flight and a rerun computes
    only the missing ones. With --export the config's cases are also written as CSV or Parquet.
    Cases sharing a path, law and model are flown together on one compiled kernel. Two runs may share a
    store: each claims the cases it computes, and waits for (or, with --no-wait, leaves) the cases the other
    has claimed. The exit status is 1 when a case crashed or ended in an error (a case whose every run
    stopped, e.g. off the path's domain, is an error); Ctrl-C stops the workers and says how many cases are stored.
    """
    from acvf_design.errors import ConfigError, ParameterError
    from acvf_design.workload import check_output_file

    if example:
        from acvf_design.sweep import EXAMPLE_CONFIG

        typer.echo(EXAMPLE_CONFIG, nl=False)
        return
    if config is None:
        raise ConfigError("a sweep needs a CONFIG file (see `acvf sweep --example`)")
    if store is None:
        raise ConfigError("a sweep needs --store PATH (the SQLite file the results go to)")
    if export is not None and export.suffix.lower() not in (".csv", ".parquet", ".pq"):
        raise ParameterError(f"--export file must end in .csv or .parquet, got {export.name!r}")
    if str(store) != ":memory:":  # both targets probed before the config is planned or any case computed
        check_output_file(store, "--store")
    check_output_file(export, "--export")
    from acvf_design.sweep import SweepInterrupted, SweepStore, export_sweep, load_config, plan, run_sweep
    from acvf_design.sweep.store import PARQUET_SUFFIXES, require_parquet

    if export is not None and export.suffix.lower() in PARQUET_SUFFIXES:
        require_parquet()  # before the run, not after it
    cfg = load_config(config, max_cases=max_cases)
    if vehicle is not None:
        from acvf_design.sixdof.identification import load_identification

        roll = load_identification(vehicle).roll
        cfg.parameters.update(
            roll_tau_s=[roll.time_constant_s], roll_rate_limit_deg_s=[roll.rate_limit_deg_s], roll_delay_s=[roll.delay_s]
        )
    if band is not None:
        from acvf_design.sim.simulate import check_band

        cfg.simulation["band"] = check_band(band)
    if dry_run:
        cases = plan(cfg)
        with SweepStore(store) as db:
            done = len(db.done_keys(c.key for c in cases))
        payload = {"cases_total": len(cases), "cases_done": done, "cases_computed": 0, "store": str(store), "config_hash": cfg.digest()}
        emit(payload, as_json, f"{cfg.source}: {len(cases)} cases, {done} already in {store}, {len(cases) - done} to compute")
        return
    try:
        summary = run_sweep(
            cfg,
            store,
            scheduler=scheduler,
            workers=workers,
            progress=not as_json,
            connect_timeout=connect_timeout,
            wait=wait,
            notify=lambda message: typer.echo(f"acvf: {message}", err=True),
        )
    except SweepInterrupted as exc:
        typer.echo(f"acvf: {exc}", err=True)
        raise typer.Exit(130) from None
    if export is not None:
        summary.export = str(export_sweep(cfg, store, export))
    payload = summary.to_dict()
    rate = f", {summary.cases_per_s:.2f} cases/s" if summary.cases_per_s else ""
    lines = [
        f"{cfg.source}: {summary.cases_total} cases, {summary.cases_done} in {store} "
        f"({summary.cases_computed} computed now in {summary.seconds:.1f} s{rate}; {summary.scheduler})",
    ]
    others = ", ".join(summary.other_runs) or "another run"
    if summary.cases_by_other_runs:
        lines.append(f"  {summary.cases_by_other_runs} cases were claimed and stored by another run ({others}) while this one waited")
    if summary.cases_left:
        lines.append(f"  {summary.cases_left} cases left to another run ({others}): claimed by it, not stored yet")
    if summary.cases_errors:
        lines.append(f"  {summary.cases_errors} cases ended in a user error (stored; see the error column)")
    if summary.cases_crashed:
        lines.append(f"  {summary.cases_crashed} cases crashed and were not stored (a rerun retries them):")
        lines += [f"    {f}" for f in summary.failures[:5]]
    if summary.export:
        lines.append(f"  exported to {summary.export}")
    emit(payload, as_json, "\n".join(lines))
    if summary.cases_failed or summary.cases_errors:
        typer.echo(
            f"acvf: error: {summary.cases_crashed} case(s) crashed (not stored; a rerun retries them) and "
            f"{summary.cases_errors} ended in an error (stored)",
            err=True,
        )
        raise typer.Exit(1)


def register(app: typer.Typer) -> None:
    """Add ``acvf sweep`` to ``app``.

    Parameters
    ----------
    app
        The typer app; :data:`acvf_design.commands.cli.COMMANDS` lists the modules whose commands it has.

    Examples
    --------
    >>> app = typer.Typer()
    >>> register(app)
    >>> [command.callback.__name__ for command in app.registered_commands]
    ['sweep']
    """
    app.command()(sweep)


__all__ = ["register"]
