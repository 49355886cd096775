"""Every check of every script in derivations/, and each script as a program (exit status, printed findings)."""

from __future__ import annotations

import importlib
import subprocess
import sys
from pathlib import Path

import pytest

DERIVATIONS = Path(__file__).resolve().parents[1] / "derivations"
SCRIPTS = sorted(DERIVATIONS.glob("eq[0-9][0-9]_*.py"))
if str(DERIVATIONS) not in sys.path:
    sys.path.insert(0, str(DERIVATIONS))  # the scripts import their shared helpers as `_common`, as when run directly

_common = importlib.import_module("_common")
STATUSES = {_common.HOLDS, _common.WRONG, _common.LOOSE, _common.NOTE}


def _module(stem: str):
    return importlib.import_module(stem)


CASES = [(script.stem, check.__name__) for script in SCRIPTS for check in _module(script.stem).CHECKS]


def test_every_equation_the_issue_names_has_a_script() -> None:
    numbers = {script.stem[2:4] for script in SCRIPTS}
    assert {"06", "10", "13", "14", "16", "19", "24"} <= numbers


@pytest.mark.parametrize(("script", "check"), CASES, ids=[f"{s}::{c}" for s, c in CASES])
def test_check(script: str, check: str) -> None:
    finding = getattr(_module(script), check)()
    assert finding.status in STATUSES and finding.text


def test_the_paper_errors_found_stay_found() -> None:
    """What the scripts established about the paper (so a change that hides a finding fails here)."""
    eq24 = _module("eq24_composite_lyapunov")
    assert eq24.check_case_outside_layer().status == _common.WRONG
    assert eq24.check_theorem1_step().status == _common.WRONG
    assert eq24.check_no_mu_repairs_it().status == _common.WRONG
    assert eq24.check_case_inside_layer().status == _common.HOLDS
    eq13 = _module("eq13_desired_course_rate")
    assert eq13.check_stable_form().status == _common.HOLDS and eq13.check_float64_behaviour().status == _common.NOTE
    assert _module("eq07_desired_course").check_continuous_at_zero().status == _common.HOLDS


def test_run_reports_a_failing_check(capsys: pytest.CaptureFixture[str]) -> None:
    def passes() -> object:
        return _common.Finding(_common.HOLDS, "fine")

    def fails() -> object:
        raise AssertionError("the paper's equation does not hold")

    assert _common.run("demo", [passes]) == 0
    assert _common.run("demo", [passes, fails]) == 1
    out = capsys.readouterr().out
    assert "FAILED  fails" in out and "1 of 2 checks passed" in out


@pytest.mark.parametrize("script", SCRIPTS, ids=[s.stem for s in SCRIPTS])
def test_script_is_a_program(script: Path) -> None:
    """Each script has a main() returning run()'s status and exits with it when run as a program."""
    text = script.read_text()
    assert text.rstrip().endswith('if __name__ == "__main__":\n    sys.exit(main())'), script.name
    assert "def main() -> int:" in text and "return run(" in text


def test_a_script_runs_as_a_program() -> None:
    """``python derivations/eq24_composite_lyapunov.py`` exits 0 and prints one line per check (the other scripts'
    checks run in-process above; a fresh interpreter for each would cost ~1 s of imports apiece)."""
    script = DERIVATIONS / "eq24_composite_lyapunov.py"
    result = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=300, cwd=DERIVATIONS.parent)
    assert result.returncode == 0, (result.stdout, result.stderr)
    checks = _module(script.stem).CHECKS
    assert f"{len(checks)} of {len(checks)} checks passed" in result.stdout and "FAILED" not in result.stdout
    assert result.stdout.count("[paper is wrong]") == 3
