"""``acvf bench``: batched simulation and V̇ sampling rates on the compiled kernels, against a scalar-C baseline."""

from __future__ import annotations

from typing import Annotated

import typer

from acvf_design.commands.common import JsonOption, emit

ORDER = 80


def bench(
    quick: Annotated[bool, typer.Option("--quick", help="Small sizes (a smoke run of every stage in seconds).")] = False,
    threads: Annotated[int | None, typer.Option("--threads", help="Threads of the compiled kernels (default: every CPU).")] = None,
    variants: Annotated[
        bool, typer.Option("--variants", help="Also time builds of the kernel: -march, vector width, libmvec or libm (1 thread each).")
    ] = False,
    as_json: JsonOption = False,
) -> None:
    """Measure the batched simulation, V̇ sampling, derive, OCP and memory; one progress line per stage on stderr.

    A stage that fails does not stop the others; it is named in the result's ``errors`` and the exit status is 1.
    """
    from acvf_design.errors import ParameterError
    from acvf_design.studies.benchmark import run_bench, summary

    if threads is not None and threads < 1:
        raise ParameterError(f"--threads must be at least 1, got {threads}")
    result = run_bench(quick=quick, progress=lambda line: typer.echo(f"acvf bench: {line}", err=True), threads=threads, variants=variants)
    emit(result, as_json, summary(result))
    if result.get("errors"):
        typer.echo(f"acvf: {len(result['errors'])} bench stage(s) failed: {', '.join(result['errors'])}", err=True)
        raise typer.Exit(1)


def register(app: typer.Typer) -> None:
    """Add ``bench`` to ``app``."""
    app.command()(bench)
