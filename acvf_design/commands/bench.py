"""``acvf bench``: batched simulation and V̇ sampling rates on the compiled kernels, against a scalar-C baseline."""

from __future__ import annotations

from collections.abc import Callable
from typing import Annotated, Any

import typer

from acvf_design.commands.options import JsonOption, emit


def bench(
    quick: Annotated[bool, typer.Option("--quick", help="Small sizes (a smoke run of every stage in seconds).")] = False,
    threads: Annotated[int | None, typer.Option("--threads", help="Threads of the compiled kernels (default: every CPU).")] = None,
    variants: Annotated[
        bool, typer.Option("--variants", help="Also time builds of the kernel: -march, vector width, libmvec or libm (1 thread each).")
    ] = False,
    report: Annotated[
        bool | None, typer.Option("--report/--no-report", help="Also time `acvf report --quick` (default: yes, except with --quick).")
    ] = None,
    as_json: JsonOption = False,
) -> None:
    """Measure the batched simulation, V̇ sampling, derive, OCP, memory, the example sweep and a JSBSim fly sweep; one progress line per stage on stderr.

    A stage that fails does not stop the others; it is named in the result's ``errors`` and the exit status is 1.
    """
    from acvf_design.errors import ParameterError
    from acvf_design.studies.benchmark import run_bench, summary

    if threads is not None and threads < 1:
        raise ParameterError(f"--threads must be at least 1, got {threads}")
    say = lambda line: typer.echo(f"acvf bench: {line}", err=True)  # noqa: E731
    result = run_bench(quick=quick, progress=say, threads=threads, variants=variants)
    _extra_stages(result, quick, report, say)
    emit(result, as_json, summary(result) + _extra_summary(result))
    if result.get("errors"):
        typer.echo(f"acvf: {len(result['errors'])} bench stage(s) failed: {', '.join(result['errors'])}", err=True)
        raise typer.Exit(1)


def _extra_stages(result: dict[str, Any], quick: bool, report: bool | None, say: Callable[[str], None]) -> None:
    """The stages above the studies: the example sweep (cases/s against the scalar loop), a fly sweep and a quick report build."""
    if result.get("sim_steps_per_s") is None:
        return
    try:
        from acvf_design.sweep.bench import sweep_benchmark

        rate = (result.get("baseline") or {}).get("sim_steps_per_s")
        result["sweep"] = sweep_benchmark(quick=quick, scalar_steps_per_s=rate, command=not quick)
        s = result["sweep"]
        say(
            f"sweep: {s['cases']} cases in {s['seconds']:.2f} s = {s['cases_per_s']:.4g} cases/s ({s.get('vs_scalar_c', 0):.2f}x the scalar-C time)"
        )
    except Exception as exc:
        result["sweep"] = {"cases_per_s": None, "error": f"{type(exc).__name__}: {' '.join(str(exc).split())[:300]}"}
        result.setdefault("errors", {})["sweep"] = result["sweep"]["error"]
    result["sweep_cases_per_s"] = result["sweep"].get("cases_per_s")
    _fly_stage(result, quick, say)
    if report is None:
        report = not quick
    if not report:
        result["report"] = {"wall_s": None, "reason": "not run (--no-report, or --quick)"}
        return
    try:
        from acvf_design.report.build import time_quick_report

        result["report"] = time_quick_report()
        say(f"report --quick: {result['report']['wall_s']:.1f} s ({result['report']['jobs']} jobs)")
    except Exception as exc:
        result["report"] = {"wall_s": None, "error": f"{type(exc).__name__}: {' '.join(str(exc).split())[:300]}"}
        result.setdefault("errors", {})["report"] = result["report"]["error"]


def _fly_stage(result: dict[str, Any], quick: bool, say: Callable[[str], None]) -> None:
    """A small ``compute = ["fly"]`` sweep on JSBSim: cases/s and JSBSim's steps/s (skipped, with the reason, without jsbsim)."""
    try:
        from acvf_design.sweep.bench import fly_benchmark

        fly = result["fly"] = fly_benchmark(quick=quick)
        if fly.get("cases_per_s") is None:
            say(f"fly: skipped ({fly.get('reason')})")
        else:
            say(
                f"fly: {fly['cases']} JSBSim flights in {fly['seconds']:.2f} s = {fly['cases_per_s']:.4g} cases/s "
                f"({fly['flight_fdm_steps_per_s']:.4g} JSBSim steps/s in the flights, {fly['jsbsim_steps_per_s']:.4g} for JSBSim alone)"
            )
    except Exception as exc:
        result["fly"] = {"cases_per_s": None, "error": f"{type(exc).__name__}: {' '.join(str(exc).split())[:300]}"}
        result.setdefault("errors", {})["fly"] = result["fly"]["error"]
    result["fly_cases_per_s"] = result["fly"].get("cases_per_s")


def _extra_summary(result: dict[str, Any]) -> str:
    lines = []
    sweep = result.get("sweep") or {}
    if sweep.get("cases_per_s"):
        ratio = f", {sweep['vs_scalar_c']:.2f}x the scalar-C time of its simulations" if sweep.get("vs_scalar_c") else ""
        lines.append(
            f"  example sweep:        {sweep['cases_per_s']:.4g} cases/s ({sweep['cases']} cases in {sweep['seconds']:.2f} s{ratio})"
        )
    fly = result.get("fly") or {}
    if fly.get("cases_per_s"):
        lines.append(
            f"  fly sweep (JSBSim):   {fly['cases_per_s']:.4g} cases/s ({fly['cases']} flights of {fly['flight_fdm_steps'] // max(1, fly['cases'])}"
            f" JSBSim steps, one core; JSBSim alone {fly['jsbsim_steps_per_s']:.4g} steps/s)"
        )
    elif fly.get("reason"):
        lines.append(f"  fly sweep (JSBSim):   skipped: {fly['reason']}")
    report = result.get("report") or {}
    if report.get("wall_s"):
        lines.append(f"  report --quick:       {report['wall_s']:.1f} s ({report['jobs']} jobs)")
    return "".join("\n" + line for line in lines)


def register(app: typer.Typer) -> None:
    """Add ``acvf bench`` to ``app``.

    Parameters
    ----------
    app
        The typer app; :data:`acvf_design.commands.cli.COMMANDS` lists the modules whose commands it has.

    Examples
    --------
    >>> app = typer.Typer()
    >>> register(app)
    >>> [command.callback.__name__ for command in app.registered_commands]
    ['bench']
    """
    app.command()(bench)


__all__ = ["register"]
