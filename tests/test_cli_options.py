"""The command line's conventions: numbers as typer tuples or their comma form, choices in --help, one way per thing, JSON errors."""

from __future__ import annotations

import json

import pytest
import typer
from cli_checks import one_line_error, run_cli

from acvf_design.commands.cli import COMMANDS, app
from acvf_design.commands.options import number_words
from acvf_design.laws import get_law, law_names

QUICK = ("--duration", "0.3", "--dt", "0.01", "--json")


def _metrics(capsys, *argv: str) -> dict:
    rc, out, err = run_cli(capsys, "simulate", *argv, *QUICK)
    assert rc == 0, err
    payload = json.loads(out)
    return {key: payload[key] for key in ("law", "control_effort", "final_error_m", "peak_accel")}


def test_start_and_wind_take_separate_numbers_or_their_comma_form(capsys):
    spaced = _metrics(capsys, "--start", "-100", "-20", "90", "--wind", "5", "30")
    assert _metrics(capsys, "--start=-100,-20,90", "--wind=5,30") == spaced
    assert _metrics(capsys, "--start", "-100,-20,90", "--wind", "5,30") == spaced
    assert _metrics(capsys) == spaced  # the defaults are Table I's start and wind


@pytest.mark.parametrize(
    ("argv", "match"),
    [
        (["--start", "1,2"], "--start needs 3 numbers X Y CHI_DEG"),
        (["--start", "1", "2"], "--start"),
        (["--start", "1", "2", "x"], "--start"),
        (["--start", "nan", "0", "0"], "--start must be finite"),
        (["--wind", "5,30,1"], "--wind needs 2 numbers SPEED DIR_DEG"),
        (["--wind", "-1", "0"], "non-negative"),
    ],
)
def test_malformed_numbers_are_one_line_errors(capsys, argv, match):
    rc, _, err = run_cli(capsys, "simulate", *argv, "--duration", "0.1")
    assert match in one_line_error(rc, err)


def test_a_repeatable_start_takes_both_forms_too():
    takes = {"--start": 1, "--wind": 1, "--maxiter": 1}
    assert number_words(["--start", "-100", "-20", "90", "--start=50,0,0", "--wind", "5", "30"], takes) == [
        "--start",
        "-100,-20,90",
        "--start",
        "50,0,0",
        "--wind",
        "5,30",
    ]
    assert number_words(["--maxiter", "--start", "--wind", "5,30"], takes) == ["--maxiter", "--start", "--wind", "5,30"]


def test_tune_refuses_a_start_short_of_numbers(capsys):
    rc, _, err = run_cli(capsys, "tune", "--start", "-100", "-20", "--maxiter", "1")
    assert "--start needs 3 numbers" in one_line_error(rc, err)


def test_box_takes_four_numbers_and_the_course_or_the_old_comma_form():
    takes = {"--box": 4, "--box-course": 2, "--samples": 1}
    assert number_words(["--box", "-150", "150", "-40", "40", "--box-course", "0", "90"], takes) == [
        "--box",
        "-150",
        "150",
        "-40",
        "40",
        "--box-course",
        "0",
        "90",
    ]
    assert number_words(["--box=-150,150,-40,40,0,90", "--samples", "64"], takes) == [
        "--box",
        "-150",
        "150",
        "-40",
        "40",
        "--box-course",
        "0",
        "90",
        "--samples",
        "64",
    ]
    assert number_words(["--box=-150,150,-40,40"], takes) == ["--box", "-150", "150", "-40", "40"]


@pytest.mark.parametrize(
    ("argv", "match"),
    [
        (["--box", "0", "0", "-1", "1"], "zero width"),
        (["--box=1,2,3"], "--box needs 4 numbers"),
        (["--box", "-1", "1", "-1", "1", "--box-course", "90", "0"], "upper end below"),
    ],
)
def test_verify_refuses_a_bad_box_in_one_line(capsys, argv, match):
    rc, _, err = run_cli(capsys, "verify", *argv)
    assert match in one_line_error(rc, err)


def test_law_names_are_case_insensitive(capsys):
    assert _metrics(capsys, "--law", "L1")["law"] == "l1"
    assert get_law("Proposed-Sign").name == "proposed-sign"
    rc, out, err = run_cli(capsys, "compare", "--laws", "PROPOSED,L1", "--duration", "0.3", "--json")
    assert rc == 0, err
    assert [row["law"] for row in json.loads(out)["rows"]] == ["proposed", "l1"]


def test_help_lists_the_choices(capsys):
    laws = "|".join(law_names())
    expected = {
        "simulate": [laws, "ccw|cw", "X Y CHI_DEG", "SPEED DIR_DEG", "NAME=VALUE"],
        "derive": [laws, "xy|ned", "double|float", "NAME=DEFAULT"],
        "fly": [f"{laws}|all", "J3Cub|c172p|c172x|FOLDER", "compiled|math|numpy"],
        "verify": ["sobol|grid", "XMIN XMAX EMIN EMAX", "CHIMIN_DEG CHIMAX_DEG"],
    }
    for command, words in expected.items():
        rc, out, _ = run_cli(capsys, command, "--help")
        flat = " ".join(out.split())
        assert rc == 0 and all(word in flat for word in words), (command, [w for w in words if w not in flat])


@pytest.mark.parametrize("option", ["--k", "--eta", "--eps", "--alpha", "--path-params"])
def test_one_way_to_set_each_thing(capsys, option):
    command = "derive" if option == "--path-params" else "simulate"
    rc, _, err = run_cli(capsys, command, option, "1")
    assert "No such option" in one_line_error(rc, err)


def test_derive_takes_the_path_as_an_option_like_every_command(capsys):
    for command in ("simulate", "fly", "ocp", "tune", "verify", "report", "derive"):
        rc, out, _ = run_cli(capsys, command, "--help")
        assert rc == 0 and "--path" in out, command


def test_errors_with_json_are_an_object_on_stdout_and_a_line_on_stderr(capsys):
    rc, out, err = run_cli(capsys, "simulate", "--law", "nope", "--json")
    assert "'nope' is not one of" in one_line_error(rc, err)
    error = json.loads(out)
    assert set(error) == {"error", "kind"} and error["kind"] == "UsageError" and err.strip().endswith(error["error"])
    rc, out, err = run_cli(capsys, "simulate", "--param", "k=0", "--duration", "0.1", "--json")
    assert json.loads(out) == {"error": "k must be positive, got 0", "kind": "ParameterError"}
    assert one_line_error(rc, err) == "acvf: error: k must be positive, got 0"
    rc, out, err = run_cli(capsys, "simulate", "--param", "k=0", "--duration", "0.1")
    assert out == "" and one_line_error(rc, err)


def test_commands_are_registered_from_one_list():
    names = [command.name for command in typer.main.get_command(app).commands.values()]
    assert names == [module.__name__.rsplit(".", 1)[1] for module in COMMANDS]


def test_an_internal_error_with_json_is_an_object_too(capsys, monkeypatch):
    import acvf_design.commands.laws as laws_command

    def broken(*args, **kwargs):
        raise RuntimeError("a bug")

    monkeypatch.setattr(laws_command, "emit", broken)
    rc, out, err = run_cli(capsys, "laws", "--json")
    assert rc == 1 and err.strip().splitlines() == ["acvf: internal error: RuntimeError: a bug (set ACVF_DEBUG=1 for a traceback)"]
    assert json.loads(out) == {"error": "RuntimeError: a bug", "kind": "InternalError"}


def test_a_result_printed_before_the_error_stays_the_only_object(capsys, monkeypatch):
    import acvf_design.commands.laws as laws_command
    from acvf_design.commands.options import emit
    from acvf_design.errors import InfeasibleError

    def emit_then_fail(payload, as_json, text):
        emit({"feasible": False}, as_json, text)
        raise InfeasibleError("no candidate met the constraints")

    monkeypatch.setattr(laws_command, "emit", emit_then_fail)
    rc, out, err = run_cli(capsys, "laws", "--json")
    assert one_line_error(rc, err) == "acvf: error: no candidate met the constraints"
    assert json.loads(out) == {"feasible": False}


@pytest.mark.parametrize(
    "argv",
    [
        ["simulate", "--start", "-100", "-20", "--json"],  # the next option read as the third number
        ["simulate", "--wind", "5"],  # the numbers run out
    ],
)
def test_an_option_short_of_numbers_says_how_many_it_needs(argv, capsys):
    rc, out, err = run_cli(capsys, *argv)
    line = one_line_error(rc, err)
    assert "needs" in line and "numbers" in line, line
    if "--json" in argv:
        assert json.loads(out)["kind"] == "ParameterError"
