"""Every study runs on a short horizon and writes its figures and data files; ``acvf study``; the example scripts."""

import csv
import importlib
import json
import runpy
import sys
from pathlib import Path

import pytest
from cli_checks import one_line_error, run_cli

from acvf_design.studies.catalog import CATALOG, run_study, study_names
from acvf_design.studies.registry import STUDIES, StudyResult, register

ROOT = Path(__file__).resolve().parents[1]

#: Files each study writes (besides NAME.json), and a short horizon that still exercises it.
EXPECTED = {
    "table1": (["table1.csv", "table1_paper_vs_toolkit.png"], 1.0),
    "fig3_parabolic": (["fig3_parabolic.csv", "fig3_parabolic.png"], 1.0),
    "fig4_polynomial": (["fig4_polynomial.csv", "fig4_polynomial.png"], 1.0),
    "fig5_comparison": (["fig5_comparison.csv", "fig5_comparison.png"], 1.0),
    "sensitivity_nelson": (["sensitivity_nelson.csv", "sensitivity_nelson.png"], 0.5),
    "sensitivity_chattering": (["sensitivity_chattering.csv", "sensitivity_chattering.png"], 0.5),
    "sensitivity_horizon": (["sensitivity_horizon.csv", "sensitivity_horizon.png"], 5.0),
    "sensitivity_effort_definition": (["sensitivity_effort_definition.csv", "sensitivity_effort_definition.png"], 1.0),
    "sensitivity_arcsine": (["sensitivity_arcsine.csv", "sensitivity_arcsine.png"], 1.0),
}


#: The registered studies with options of their own, each run on a reduced set-up by a test below
#: (``tuned``, ``montecarlo_laws`` and ``wind_envelope`` by tests/test_tune.py, tests/test_montecarlo_laws.py and
#: tests/test_wind_envelope.py).
OTHERS = ("ocp_gap", "general_curves", "tuned", "montecarlo_laws", "sixdof_table1", "sixdof_sec6", "wind_envelope")


def test_the_catalog_names_every_registered_study_and_its_module():
    assert set(study_names()) == set(EXPECTED) | set(OTHERS)
    for module in set(CATALOG.values()):
        importlib.import_module(f"acvf_design.studies.{module}")
    assert set(study_names()) == set(STUDIES)
    assert all(STUDIES[name].__module__ == f"acvf_design.studies.{module}" for name, module in CATALOG.items())


def test_the_registry_refuses_a_second_study_of_one_name_and_results_print_short():
    with pytest.raises(ValueError, match="registered twice"):
        register("table1")(lambda: None)
    result = StudyResult("x", {"study": "x", "values": list(range(1000))}, [{"a": 1.0}])
    assert len(repr(result)) < 120 and result.to_dict() == result.data


def test_ocp_gap_study_on_one_scenario_writes_its_files(tmp_path):
    result = run_study("ocp_gap", out=tmp_path, scenarios=["table1"], intervals=30, laws=["proposed"])
    result.close()
    data = json.loads((tmp_path / "ocp_gap.json").read_text())
    (item,) = data["scenarios"]
    assert item["scenario"] == "table1" and item["figure"] == "ocp_gap_table1.png" and item["intervals"] == 30
    assert [row["law"] for row in item["laws"]] == ["proposed"]
    assert (tmp_path / "ocp_gap_table1.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_sixdof_studies_on_a_short_horizon_write_their_files(tmp_path):
    result = run_study("sixdof_table1", out=tmp_path, laws=["proposed"], duration=5.0, turbulence="none")
    result.close()
    data = json.loads((tmp_path / "sixdof_table1.json").read_text())
    assert [row["law"] for row in data["rows"]] == ["proposed"] and data["scenario"]["scale"] > 1
    assert (tmp_path / "sixdof_table1.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    result = run_study("sixdof_sec6", out=tmp_path, duration=5.0)
    result.close()
    assert (tmp_path / "sixdof_sec6.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_general_curves_study_on_a_short_horizon_writes_its_files(tmp_path):
    result = run_study("general_curves", out=tmp_path, duration=1.0, directions=("ccw",), samples=2**8, baselines=False, progress=False)
    result.close()
    data = json.loads((tmp_path / "general_curves.json").read_text())
    assert data["study"] == "general_curves" and data["duration"] == 1.0
    assert [row["curve"] for row in data["rows"]] == [
        "circle R = 50 m",
        "ellipse 80 x 40 m",
        "Cassini oval c = 40, a = 50",
        "figure-eight 60 x 30 m",
    ]
    assert [row["curve"] for row in data["checks"]["ocp"]] == ["circle R = 50 m", "ellipse 80 x 40 m"]
    with open(tmp_path / "general_curves.csv", newline="") as handle:
        rows = list(csv.DictReader(handle))
    assert len(rows) == 4 and rows[0]["start.x"] == "90.0"
    for stem in ("general_curves", "general_curves_checks"):
        assert (tmp_path / f"{stem}.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("name", list(EXPECTED))
def test_study_runs_on_a_short_horizon_and_writes_its_files(name, tmp_path):
    files, duration = EXPECTED[name]
    result = run_study(name, out=tmp_path, duration=duration)
    result.close()
    data = json.loads((tmp_path / f"{name}.json").read_text())
    assert data["study"] == name
    for file in files:
        path = tmp_path / file
        assert path.is_file() and path.stat().st_size > 0, file
        if file.endswith(".png"):
            assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    with open(tmp_path / f"{name}.csv", newline="") as handle:
        rows = list(csv.DictReader(handle))
    assert rows and len(rows) == len(result.rows)


def test_table1_study_marks_what_reproduces(tmp_path):
    result = run_study("table1", duration=1.0, laws=["proposed", "nelson", "arcsine"])
    rows = {(row["law"], row["metric"]): row for row in result.rows}
    assert set(rows) == {(law, m) for law in ("proposed", "nelson", "arcsine") for m in ("settling_time_s", "control_effort")}
    # At 1 s nothing has settled: the settling rows cannot reproduce and have no difference (never a NaN).
    for law in ("proposed", "nelson", "arcsine"):
        assert rows[(law, "settling_time_s")]["toolkit"] is None and rows[(law, "settling_time_s")]["reproduces"] is False
        effort = rows[(law, "control_effort")]
        assert effort["difference"] == pytest.approx(effort["toolkit"] - effort["paper"])
    assert rows[("arcsine", "control_effort")]["reconstruction"] is True
    result.close()


def test_sensitivity_nelson_flags_chattering_as_unresolved():
    result = run_study("sensitivity_nelson", duration=0.5, kappas=(1.0, 5.0), epss=(1.0, 0.001))
    by_case = {(row["kappa"], row["eps"]): row for row in result.rows}
    # kappa*dt/eps = 5 > 2.785: RK4 cannot resolve the boundary layer at 1 ms.
    assert by_case[(5.0, 0.001)]["rk4_boundary_layer_stable"] is False and by_case[(5.0, 0.001)]["step_converged"] is False
    assert by_case[(1.0, 1.0)]["rk4_boundary_layer_stable"] is True and by_case[(1.0, 1.0)]["step_converged"] is True
    result.close()


def test_acvf_study_writes_the_study_files_and_lists_them(tmp_path, capsys):
    rc, out, err = run_cli(capsys, "study", "fig4_polynomial", "--out", str(tmp_path), "--duration", "0.5", "--json")
    assert rc == 0, err
    payload = json.loads(out)
    assert payload["study"] == "fig4_polynomial" and payload["out"] == str(tmp_path)
    assert {Path(f).name for f in payload["files"]} == {"fig4_polynomial.json", "fig4_polynomial.csv", "fig4_polynomial.png"}
    assert all(Path(f).is_file() for f in payload["files"])
    rc, out, err = run_cli(capsys, "study", "table1", "--out", str(tmp_path), "--duration", "0.5", "--set", 'laws=["proposed"]')
    assert rc == 0, err
    assert [Path(line).name for line in out.splitlines()] == ["table1.json", "table1.csv", "table1_paper_vs_toolkit.png"]
    assert {row["law"] for row in json.loads((tmp_path / "table1.json").read_text())["rows"]} == {"proposed"}


def test_acvf_study_lists_every_study(capsys):
    rc, out, err = run_cli(capsys, "study", "--list", "--json")
    assert rc == 0, err
    names = [s["name"] for s in json.loads(out)["studies"]]
    assert names == [*study_names(), "stability_sweep"] and all(s["summary"] for s in json.loads(out)["studies"])
    rc, out, _ = run_cli(capsys, "study", "--help")
    assert rc == 0 and "montecarlo_laws" in out and "stability_sweep" in out


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (("study", "table1", "--out", "{tmp}/never", "--duration", "0"), "--duration must be a positive number"),
        (("study", "table1"), "needs --out DIR"),
        (("study",), "give a study NAME"),
        (("study", "nope", "--out", "{tmp}/never"), "nope"),
        (("study", "ocp_gap", "--out", "{tmp}/never", "--duration", "1"), "has no option duration"),
        (("study", "table1", "--out", "{tmp}/never", "--set", "laws"), "NAME=VALUE"),
    ],
)
def test_acvf_study_refuses_bad_input_with_one_line_and_exit_2(argv, message, tmp_path, capsys):
    rc, _, err = run_cli(capsys, *[a.format(tmp=tmp_path) for a in argv])
    assert message in one_line_error(rc, err)
    assert not (tmp_path / "never").exists()


def test_sensitivity_findings_are_computed_from_the_rows():
    """The Nelson finding states the resolved runs' numbers, so it changes when they change (no fixed '4.11 s')."""
    result = run_study("sensitivity_nelson", duration=0.5, kappas=(1.0, 5.0), epss=(1.0, 0.001))
    finding, facts = result.data["finding"], result.data["finding_facts"]
    resolved = [r for r in result.rows if r["step_converged"]]
    assert facts["resolved_runs"] == len(resolved) and f"The {len(resolved)} resolved runs" in finding
    efforts = [r["control_effort"] for r in resolved]
    assert facts["resolved_effort_range"] == [min(efforts), max(efforts)]
    assert f"{min(efforts):.4g}" in finding
    settles = [r["settling_time_s"] for r in resolved if r["settling_time_s"] is not None]
    assert ("settling times of" in finding) == bool(settles)  # at 0.5 s nothing settles: no settling time is claimed
    result.close()
    from acvf_design.studies.sensitivity import horizon_finding, nelson_finding

    rows = [
        {"kappa": 1.0, "eps": 1.0, "step_converged": True, "control_effort": 300.0, "settling_time_s": 4.2},
        {"kappa": 5.0, "eps": 0.001, "step_converged": False, "control_effort": 1560.0, "settling_time_s": 4.1},
    ]
    text, facts = nelson_finding(rows, {"control_effort": 1560.8, "settling_time_s": 4.11})
    assert "efforts of 300 m²/s³, below the published 1560.8" in text and "4.200 s (against the published 4.11 s)" in text
    assert facts["published_effort_within_1_percent"] == [{"kappa": 5.0, "eps": 0.001, "resolved": False}] and "all unresolved" in text
    horizon_rows = [
        {"law": "proposed", "horizon_s": 5.0, "control_effort": 1.0},
        {"law": "proposed", "horizon_s": 10.0, "control_effort": 2.0},
        {"law": "proposed", "horizon_s": None, "control_effort": None, "paper_effort_at_15_s": 3.0, "horizon_reaching_paper_effort_s": None},
    ]
    text, facts = horizon_finding(horizon_rows)
    assert facts["proposed"]["effort_increases_with_horizon"] and "the published 3 is not reached within the run" in text


EXAMPLES = sorted((ROOT / "studies").glob("*.py"))


def test_the_examples_folder_holds_a_few_documented_scripts():
    assert 2 <= len(EXAMPLES) <= 8
    for script in EXAMPLES:
        text = script.read_text()
        assert text.startswith('"""') and f"python studies/{script.name}" in text, script.name
        assert "import acvf_design as acvf" in text, script.name


@pytest.mark.parametrize("script", EXAMPLES, ids=lambda p: p.name)
def test_each_example_script_runs_quickly(script, monkeypatch, capsys):
    """Each script run as ``__main__`` in this process with a short horizon: it prints and exits cleanly."""
    monkeypatch.setattr(sys, "argv", [str(script), "--duration", "0.5"])
    runpy.run_path(str(script), run_name="__main__")
    assert capsys.readouterr().out.strip()


def test_acvf_study_stability_sweep_runs_the_reports_grids(tmp_path, capsys, monkeypatch):
    """The sweep itself is tested in test_sweep.py; here only what the command passes and writes (a stand-in sweep)."""
    import matplotlib.pyplot as plt

    from acvf_design.report.config import DEFAULT
    from acvf_design.sweep import stability_map

    seen = {}

    class Maps:
        def to_dict(self):
            return {"settings": {"k_values": list(seen["k_values"])}}

        def plot(self):
            return plt.figure()

    def fake(store, **kwargs):
        seen.update(kwargs, store=store)
        return Maps()

    monkeypatch.setattr(stability_map, "stability_maps", fake)
    rc, out, err = run_cli(capsys, "study", "stability_sweep", "--out", str(tmp_path), "--duration", "2")
    assert rc == 0, err
    assert seen["k_values"] == DEFAULT.map_k and seen["wind_speeds"] == DEFAULT.map_wind_speeds and seen["duration"] == 2.0
    assert seen["store"] == tmp_path / "stability_sweep.sqlite"
    assert [Path(line).name for line in out.splitlines()] == ["stability_sweep.json", "stability_sweep.png"]
