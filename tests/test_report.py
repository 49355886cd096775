"""``acvf report``: the page parses, every file it references exists, every number shown equals results.json.

The quick report of the paper's scenarios and a quick report of a user's path are each built ONCE per
test session (module-scoped fixtures); the tests that build or read a real report are marked ``slow``
(``pytest -m "not slow"`` leaves them out); the remaining tests use a stub section list, so they run in
well under a second each.
"""

from __future__ import annotations

import contextlib
import io
import json
import math
import os
import re
import subprocess
import sys
from html.parser import HTMLParser
from pathlib import Path

import pytest

from acvf_design.commands import cli
from acvf_design.report import ReportOptions, build_report, fmt, is_report, resolve
from acvf_design.report import build as build_module
from acvf_design.report.section import Section
from acvf_design.report.tables import MISSING, pointer

VOID = {"area", "base", "br", "col", "embed", "hr", "img", "input", "link", "meta", "source", "track", "wbr"}
NUMBER = re.compile(r"^[+\-−]?\d[\d,]*(\.\d+)?(e[+\-]?\d+)?( ?%|×)?$")


class PageParser(HTMLParser):
    """Checks that tags nest and close, and collects links, images and the values that carry a data-key."""

    def __init__(self) -> None:
        super().__init__(convert_charrefs=True)
        self.stack: list[str] = []
        self.errors: list[str] = []
        self.links: list[str] = []
        self.ids: set[str] = set()
        self.values: list[dict] = []  # {"key", "fmt", "text", "tag"}
        self.cells: list[dict] = []  # every <td>: {"key", "text"}
        self._capture: list[dict] = []
        self.doctype = False

    def handle_decl(self, decl: str) -> None:
        self.doctype = self.doctype or decl.lower() == "doctype html"

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        a = dict(attrs)
        if "id" in a:
            self.ids.add(a["id"] or "")
        for name in ("src", "href"):
            if a.get(name):
                self.links.append(a[name] or "")
        if tag in VOID:
            return
        self.stack.append(tag)
        if tag == "td" or "data-key" in a:
            self._capture.append({"tag": tag, "key": a.get("data-key"), "fmt": a.get("data-fmt"), "text": "", "depth": len(self.stack)})

    def handle_startendtag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        self.handle_starttag(tag, attrs)
        if tag not in VOID:
            self.handle_endtag(tag)

    def handle_endtag(self, tag: str) -> None:
        if tag in VOID:
            return
        if not self.stack or self.stack[-1] != tag:
            self.errors.append(f"</{tag}> closes <{self.stack[-1] if self.stack else 'nothing'}> at line {self.getpos()[0]}")
            return
        while self._capture and self._capture[-1]["depth"] == len(self.stack):
            item = self._capture.pop()
            text = " ".join(item["text"].split())
            if item["tag"] == "td":
                self.cells.append({"key": item["key"], "text": text})
            if item["key"] is not None:
                self.values.append({**item, "text": text})
        self.stack.pop()

    def handle_data(self, data: str) -> None:
        for item in self._capture:
            item["text"] += data


def parse_page(folder: Path) -> PageParser:
    parser = PageParser()
    parser.feed((folder / "index.html").read_text(encoding="utf-8"))
    parser.close()
    return parser


def strict_json(path: Path) -> dict:
    def refuse(name: str) -> None:
        raise ValueError(f"{path}: {name} in JSON")

    return json.loads(path.read_text(encoding="utf-8"), parse_constant=refuse)


@pytest.fixture(scope="module")
def paper_report(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("paper") / "report"
    outcome = build_report(ReportOptions(out=out, quick=True, command=["acvf", "report", "--quick"]), progress=False)
    assert outcome.failed_parts == [], outcome.failed_parts
    return out


@pytest.fixture(scope="module")
def user_report(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict]:
    """A quick report on a user's parabola through the command line (in this process), with its --json answer.

    Its sections run one after another in this process (``--jobs 1``), reusing what the paper's report derived; the
    report for a user's curve below runs them in worker processes, as ``acvf report`` does by default.
    """
    out = tmp_path_factory.mktemp("user") / "mine"
    stdout = io.StringIO()
    with contextlib.redirect_stdout(stdout):
        status = cli.main(
            ["report", "--quick", "--path", "0.004*x**2", "--start=-60,-30,60", "--wind", "4,90", "--out", str(out), "--json", "--jobs", "1"]
        )
    assert status == 0
    return out, json.loads(stdout.getvalue())


@pytest.mark.slow
@pytest.mark.parametrize("which", ["paper", "user"])
def test_the_page_parses_and_has_every_section(which, paper_report, user_report):
    folder = paper_report if which == "paper" else user_report[0]
    page = parse_page(folder)
    assert page.doctype and not page.errors and not page.stack, page.errors[:5]
    results = strict_json(folder / "results.json")
    assert results["report"]["sections"] == [key for key, _, _ in build_module.SECTIONS]
    for key in results["report"]["sections"]:
        assert key in page.ids
        assert results[key]["status"] == "ok", (key, results[key]["failures"])


@pytest.mark.slow
@pytest.mark.parametrize("which", ["paper", "user"])
def test_every_referenced_file_exists(which, paper_report, user_report):
    folder = paper_report if which == "paper" else user_report[0]
    page = parse_page(folder)
    local = [link for link in page.links if not link.startswith(("#", "http:", "https:", "mailto:"))]
    assert "results.json" in local and "summary.md" in local
    figures = [link for link in local if link.startswith("figures/")]
    assert len(figures) >= (10 if which == "paper" else 3)
    for link in local:
        assert (folder / link).is_file() and (folder / link).stat().st_size > 0, link
    for link in figures:
        head = (folder / link).read_bytes()[:64]
        assert head.startswith(b"\x89PNG\r\n\x1a\n") if link.endswith(".png") else b"<svg" in (folder / link).read_bytes()[:2000], link
    for name in strict_json(folder / "results.json")["report"]["files"]:
        assert (folder / name).is_file(), name
    assert not list(folder.parent.glob(f".{folder.name}.*")), "temporary build folders left behind"


@pytest.mark.slow
@pytest.mark.parametrize("which", ["paper", "user"])
def test_every_number_shown_equals_results_json(which, paper_report, user_report):
    folder = paper_report if which == "paper" else user_report[0]
    page = parse_page(folder)
    results = strict_json(folder / "results.json")
    assert len(page.values) > (300 if which == "paper" else 60)
    for item in page.values:
        value = resolve(results, item["key"])
        assert fmt(value, item["fmt"]) == item["text"], item
    # a table cell that shows a number is one of those (no number on the page without its place in results.json)
    unkeyed = [c["text"] for c in page.cells if c["key"] is None and NUMBER.match(c["text"])]
    assert unkeyed == []


@pytest.mark.slow
def test_table1_rows_are_the_toolkit_numbers_beside_the_paper(paper_report):
    results = strict_json(paper_report / "results.json")
    laws = results["reproduction"]["table1"]["laws"]
    assert list(laws) == ["proposed", "nelson", "arcsine"]
    assert laws["arcsine"]["reconstruction"] is True
    proposed = laws["proposed"]["settling_time_s"]
    # The quick report's 5 s horizon still contains the settling (4.2479 s): it reproduces; the paper's 4.24 s is kept beside it.
    assert proposed["paper"] == 4.24 and proposed["toolkit"] == pytest.approx(4.2479, abs=1e-4) and proposed["reproduces"] is True
    # ...but its effort over 5 s is not Table I's 15 s effort, and the page must not say it reproduces.
    effort = laws["proposed"]["control_effort"]
    assert effort["paper"] == 342.5 and effort["reproduces"] is False and effort["toolkit"] < 342.5
    html = (paper_report / "index.html").read_text(encoding="utf-8")
    assert "RECONSTRUCTION" in html and "Quick mode" in html


@pytest.mark.slow
def test_stability_verdicts_come_from_the_verification(paper_report):
    results = strict_json(paper_report / "results.json")
    stability = results["stability"]
    cases = stability["verification"]
    summary = stability["summary"]
    assert summary["cases"] == len(cases) >= 3
    statuses = [case["composite"]["status"] for case in cases.values()]
    assert summary["composite"]["counterexample"] == statuses.count("counterexample")
    sinusoid = cases["sinusoid"]
    # Theorem 1's composite Vdot is positive somewhere off the manifold; Proposition 1 holds on it; (18) is an identity.
    assert sinusoid["composite"]["counterexample"]["vdot"] > 0
    assert sinusoid["manifold"]["status"] == "certified" and sinusoid["reaching"]["symbolic_identity"] is True
    assert stability["maps"]["gains"]["settled_fraction"]


@pytest.mark.slow
def test_optimality_gap_is_a_ratio_to_the_bound(paper_report):
    results = strict_json(paper_report / "results.json")
    opt = results["optimality"]
    assert "not a certified minimum" in opt["bound_kind"]
    rows = {row["law"]: row for row in opt["table1"]["laws"]}
    proposed = rows["proposed"]
    assert proposed["settled"] and proposed["bound_at_settling"] > 0
    assert proposed["effort_over_best_found"] == pytest.approx(proposed["control_effort"] / proposed["bound_at_settling"])
    assert proposed["effort_over_best_found"] >= 1.0 - 1e-6  # the law is a feasible point of the problem it is compared with
    assert (paper_report / "figures" / "optimality_table1_front.png").is_file()


@pytest.mark.slow
def test_the_wind_envelope_section_says_which_laws_keep_bounded_drift(paper_report):
    results = strict_json(paper_report / "results.json")
    section = results["wind_envelope"]
    env = section["envelope"]
    assert section["sizes"]["quick"] is True and env["laws"] == ["proposed", "gvf"] and env["ratios"][-1] == 1.5
    for law in env["laws"]:
        runs = [r for r in env["runs"] if r["law"] == law]
        for worst in env["worst"][law]:
            at = [r for r in runs if r["ratio"] == worst["ratio"]]
            assert worst["drift_m"] == max(r["drift_m"] for r in at) and worst["bounded"] == all(r["bounded"] for r in at)
        up_to = env["verdicts"][law]["bounded_up_to"]
        assert all(w["bounded"] for w in env["worst"][law] if up_to is not None and w["ratio"] <= up_to)
    # above the airspeed in a cross wind the path cannot be held and no law keeps the drift bounded
    assert all(h["holdable"] is None for h in env["holdable"] if h["ratio"] > 1.0 and h["direction_deg"] in (90.0, 270.0))
    assert not any(r["bounded"] for r in env["runs"] if r["ratio"] > 1.0 and r["direction_deg"] in (90.0, 270.0))
    groups = section["findings"]["groups"]
    assert sorted(law for g in groups for law in g["laws"].split(", ")) == sorted(env["laws"])
    html = (paper_report / "index.html").read_text(encoding="utf-8")
    assert "Bounded drift in every wind direction" in html and (paper_report / "figures" / "wind_envelope_drift.png").is_file()


@pytest.mark.slow
def test_summary_repeats_the_page_numbers(paper_report):
    results = strict_json(paper_report / "results.json")
    summary = (paper_report / "summary.md").read_text(encoding="utf-8")
    proposed = results["reproduction"]["table1"]["laws"]["proposed"]
    assert fmt(proposed["settling_time_s"]["toolkit"], "f4") in summary
    assert fmt(proposed["control_effort"]["toolkit"], "f2") in summary
    assert "quick mode" in summary and "Theorem 1" in summary


@pytest.mark.slow
def test_a_report_for_a_user_path(user_report):
    folder, answer = user_report
    assert answer["mode"] == "user" and answer["quick"] is True and answer["failed_parts"] == []
    assert Path(answer["index"]) == folder / "index.html"
    results = strict_json(folder / "results.json")
    assert results["report"]["user_path"] == "0.004*x**2"
    assert results["reproduction"]["applies_to"] == "the paper's scenarios only"
    rows = results["baselines"]["scenarios"]["user"]["rows"]
    from acvf_design.laws import law_names

    assert [row["law"] for row in rows] == law_names()
    setup = results["baselines"]["scenarios"]["user"]["setup"]
    assert setup["start"] == {"x": -60.0, "y": -30.0, "chi_deg": 60.0} and setup["model"]["wind_speed"] == 4.0
    assert results["stability"]["verification"]["user"]["problem"]["path"] == "0.004*x**2"
    guidance = (folder / "code" / "guidance.c").read_text(encoding="utf-8")
    assert "0.004*x**2" in guidance and "acvf_guidance" in guidance
    opt = results["optimality"]
    assert "user" in opt.get("bounds", {}) or any(f["part"] == "best found on user" for f in opt["failures"])


BAD = [
    (["--path", "x +* 2"], "path"),
    (["--jobs", "0"], "--jobs"),
    (["--path", "0.01*x**2", "--wind", "12,0"], "airspeed"),
    (["--path", "0.01*x**2", "--duration", "0"], "--duration"),
    (["--path", "log(x)", "--start=-100,-20,90"], "domain"),
    (["--start=0,0,0"], "only apply with --path"),
    (["--direction", "cw"], "only apply with --path"),
    (["--path", "0.01*x**2", "--direction", "cw"], "explicit path"),
    (["--path", "0.01*x**2", "--start", "1,2"], "--start"),
]


@pytest.mark.slow
def test_a_report_for_a_user_curve_flown_clockwise(tmp_path):
    """The one real report built with the command's default --jobs (its sections in worker processes, as a user's run)."""
    out = tmp_path / "circle"
    args = ["report", "--quick", "--path", "implicit: x**2 + y**2 - 2500", "--direction", "cw", "--start=90,40,180", "--out", str(out)]
    assert cli.main(args) == 0
    results = json.loads((out / "results.json").read_text())
    assert results["report"]["user_direction"] == "cw"
    assert results["report"]["failed_parts"] == []
    page = (out / "index.html").read_text()
    assert "(cw)" in page
    assert "sweep map covers explicit paths" in page


@pytest.mark.parametrize(("args", "needle"), BAD)
def test_bad_input_is_one_line_and_writes_nothing(args, needle, tmp_path, capsys):
    out = tmp_path / "never"
    assert cli.main(["report", "--quick", *args, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("acvf: error:") and "\n" not in err and needle in err, err
    assert not out.exists() and list(tmp_path.iterdir()) == []


def test_bad_input_from_the_shell_is_one_line_and_exit_2(tmp_path):
    done = subprocess.run(
        [sys.executable, "-m", "acvf_design.commands.cli", "report", "--path", "x +* 2", "--out", str(tmp_path / "r")],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 2 and done.stdout == ""
    assert done.stderr.strip().count("\n") == 0 and done.stderr.startswith("acvf: error:")
    assert not (tmp_path / "r").exists()


def test_out_that_is_not_a_report_is_refused(tmp_path, capsys):
    folder = tmp_path / "mine"
    folder.mkdir()
    (folder / "notes.txt").write_text("keep me")
    assert cli.main(["report", "--quick", "--out", str(folder)]) == 2
    assert "does not hold an acvf report" in capsys.readouterr().err
    assert (folder / "notes.txt").read_text() == "keep me"


# ---- the build's failure design, on a stub section list (fast) -------------------------------------------


def _good(ctx, sec: Section) -> None:
    sec.put(["x"], 1.5)
    sec.p("a value {}", sec.cell(["x"], "f2"))


def _partly_broken(ctx, sec: Section) -> None:
    with sec.part("the broken part"):
        raise RuntimeError("boom\nsecond line")
    sec.put(["after"], 2)


def _not_applicable(ctx, sec: Section) -> None:
    from acvf_design.errors import ParameterError

    with sec.part("a check"):
        raise ParameterError("does not apply here")


def test_a_failing_part_is_shown_in_the_page_and_the_rest_still_renders(tmp_path, monkeypatch):
    stub = (("good", "Good", _good), ("broken", "Broken", _partly_broken), ("na", "Not applicable", _not_applicable))
    monkeypatch.setattr(build_module, "SECTIONS", stub)
    outcome = build_report(ReportOptions(out=tmp_path / "r"), progress=False)
    assert [f["part"] for f in outcome.failed_parts] == ["the broken part"]
    results = strict_json(tmp_path / "r" / "results.json")
    assert results["broken"]["status"] == "partial" and results["broken"]["after"] == 2
    assert results["na"]["status"] == "ok" and results["na"]["failures"][0]["kind"] == "not available"
    html = (tmp_path / "r" / "index.html").read_text(encoding="utf-8")
    assert "the broken part failed: RuntimeError: boom second line" in html
    assert "a check: not available: does not apply here" in html
    assert 'data-key="/good/x" data-fmt="f2">1.50<' in html


def test_the_command_exits_1_when_a_part_failed(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(build_module, "SECTIONS", (("broken", "Broken", _partly_broken),))
    assert cli.main(["report", "--out", str(tmp_path / "r")]) == 1
    assert "1 part(s) of the report failed" in capsys.readouterr().err
    assert is_report(tmp_path / "r")


def test_a_failed_build_leaves_the_previous_report_untouched(tmp_path, monkeypatch):
    monkeypatch.setattr(build_module, "SECTIONS", (("good", "Good", _good),))
    target = tmp_path / "r"
    build_report(ReportOptions(out=target), progress=False)
    before = (target / "index.html").read_text(encoding="utf-8")

    def broken_render(results, sections):
        raise OSError("disk full")

    monkeypatch.setattr("acvf_design.report.build.render_html", broken_render)
    with pytest.raises(OSError, match="disk full"):
        build_report(ReportOptions(out=target), progress=False)
    assert (target / "index.html").read_text(encoding="utf-8") == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r"]


def test_an_earlier_report_is_replaced(tmp_path, monkeypatch):
    monkeypatch.setattr(build_module, "SECTIONS", (("good", "Good", _good),))
    target = tmp_path / "r"
    build_report(ReportOptions(out=target), progress=False)
    (target / "stale.txt").write_text("from the last build")
    build_report(ReportOptions(out=target), progress=False)
    assert not (target / "stale.txt").exists() and is_report(target)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r"]


# ---- the one formatting function --------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("value", "spec", "text"),
    [
        (None, "f2", MISSING),
        (math.nan, "g4", MISSING),
        (342.7488, "f2", "342.75"),
        (-0.00001, "f4", "0.0000"),
        (4.2478690, "f4", "4.2479"),
        (0.01, "pct0", "1 %"),
        (-0.7193, "dpct2", "-71.93 %"),
        (1.139017, "x3", "1.139×"),
        (True, "yesno", "yes"),
        (64, "int", "64"),
        (2.56e-05, "e3", "2.560e-05"),
        ("certified", "text", "certified"),
    ],
)
def test_fmt(value, spec, text):
    assert fmt(value, spec) == text


def test_provenance_names_the_commit_or_says_unknown(tmp_path):
    from acvf_design.report.provenance import git_commit

    assert git_commit(tmp_path) == {"commit": "unknown", "dirty": None, "checkout": None}
    here = git_commit(Path(__file__).resolve().parents[1])
    if (Path(__file__).resolve().parents[1] / ".git").exists():
        assert re.fullmatch(r"[0-9a-f]{40}", str(here["commit"]))


def test_pointers_round_trip():
    doc = {"a/b": [{"c~d": 3}]}
    assert resolve(doc, pointer(["a/b", 0, "c~d"])) == 3
    with pytest.raises(KeyError):
        resolve(doc, "/missing")


def _figure(ctx, sec: Section) -> None:
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(2, 2))
    ax.plot([0, 1], [0, 1])
    sec.figure(fig, "line", "a line")
    ctx.comparisons["shared"] = 41.5
    sec.put(["pid_free"], 3)


def _reads_shared(ctx, sec: Section) -> None:
    sec.put(["shared"], ctx.comparisons.get("shared"))  # set by the section before it in its chain


def _reads_results(ctx, sec: Section) -> None:
    sec.put(["seen"], sorted(ctx.results))


@pytest.mark.slow
def test_sections_in_parallel_give_the_same_results(tmp_path, monkeypatch):
    stub = (
        ("fig", "Figure", _figure),
        ("good", "Good", _good),
        ("after_fig", "After the figure", _reads_shared),
        ("broken", "Broken", _partly_broken),
        ("end", "End", _reads_results),
    )
    monkeypatch.setattr(build_module, "SECTIONS", stub)
    monkeypatch.setattr(build_module, "CHAINS", (("fig", "after_fig"),))
    monkeypatch.setattr(build_module, "LAST", ("end",))
    serial = build_report(ReportOptions(out=tmp_path / "a", jobs=1), progress=False)
    parallel = build_report(ReportOptions(out=tmp_path / "b", jobs=2), progress=False)

    def strip(results: dict) -> dict:
        return {k: {kk: vv for kk, vv in v.items() if kk != "elapsed_s"} if isinstance(v, dict) else v for k, v in results.items()}

    a, b = strict_json(tmp_path / "a" / "results.json"), strict_json(tmp_path / "b" / "results.json")
    assert strip(a) == strip(b) and list(a) == list(b)
    assert b["after_fig"]["shared"] == 41.5 and b["end"]["seen"] == ["after_fig", "broken", "fig", "good"]
    assert (tmp_path / "b" / "figures" / "fig_line.png").read_bytes() == (tmp_path / "a" / "figures" / "fig_line.png").read_bytes()
    assert [f["part"] for f in parallel.failed_parts] == [f["part"] for f in serial.failed_parts] == ["the broken part"]


def test_stale_building_folders_are_removed_and_a_lost_swap_is_recovered(tmp_path, monkeypatch):
    from acvf_design.fileio import remove_stale_builds

    monkeypatch.setattr(build_module, "SECTIONS", (("good", "Good", _good),))
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True, check=True)
    dead_pid = int(dead.stdout)
    (tmp_path / f".r.building-{dead_pid}-abc").mkdir()
    (tmp_path / f".r.building-{os.getpid()}-live").mkdir()  # a build of this process: kept
    (tmp_path / ".other.building-1-x").mkdir()  # another report's: not ours to judge
    build_report(ReportOptions(out=tmp_path / "r"), progress=False)
    names = sorted(p.name for p in tmp_path.iterdir())
    assert names == [".other.building-1-x", f".r.building-{os.getpid()}-live", "r"]
    # a crash between the two renames of a swap: the old report is the only copy, and comes back
    os.rename(tmp_path / "r", tmp_path / f".r.old-{dead_pid}-zz")
    remove_stale_builds(tmp_path / "r")
    assert is_report(tmp_path / "r")
