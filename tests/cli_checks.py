"""Shared checks of the command line's contract for the test modules: run ``acvf`` in this process, one-line errors."""

from __future__ import annotations

import json

from acvf_design.commands.cli import main


def run_cli(capsys, *argv: str) -> tuple[int, str, str]:
    """``acvf ARGV`` in this process: its exit status, stdout and stderr (pytest's ``capsys``)."""
    rc = main(list(argv))
    out = capsys.readouterr()
    return rc, out.out, out.err


def one_line_error(rc: int, err: str) -> str:
    """The one ``acvf: error:`` line of a refusal (exit status 2), with no traceback and no internal error."""
    assert rc == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("acvf: error: "), err
    assert "Traceback" not in err and "internal error" not in err, err
    return lines[0]


def json_error(out: str, line: str) -> str:
    """The ``kind`` of the error object a refusal with ``--json`` prints on stdout: its only output there, naming ``line``'s message."""
    error = json.loads(out)
    assert set(error) == {"error", "kind"} and error["error"] == line.removeprefix("acvf: error: "), (out, line)
    return error["kind"]
