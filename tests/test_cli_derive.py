"""``acvf derive`` as a user runs it: its files, its determinism across processes and its refusals.

The runs whose point is the process run as fresh ``acvf derive`` processes, concurrently, each with a
cache folder of its own: the two hash seeds (byte-identical output needs two interpreters, each cold), and
the hostile texts whose harm or noise would show only in a real process (a shell command run through
``os.system``, a parser warning printed as a second line on stderr). Every other case runs in this
process through ``cli.main``, the function the ``acvf`` script calls (the same parsing, messages and exit
codes, without a ~1 s interpreter start each).
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest

from acvf_design import __version__
from acvf_design.commands.cli import main

FILES = ("guidance.py", "guidance.c", "guidance.h", "derivation.md", "example_main.c", "test_runner.c", "test_vectors.csv", "Makefile", "README.md")


def _run(args: list[str], cwd: Path, cache: Path, hash_seed: str = "0") -> subprocess.CompletedProcess[str]:
    env = dict(os.environ, ACVF_CACHE_DIR=str(cache), PYTHONHASHSEED=hash_seed)
    env.pop("ACVF_DEBUG", None)
    return subprocess.run(
        [sys.executable, "-m", "acvf_design.commands.cli", "derive", *args], cwd=cwd, env=env, capture_output=True, text=True, timeout=120
    )


def _parallel(jobs: list[tuple[list[str], Path, Path, str]]) -> list[subprocess.CompletedProcess[str]]:
    with ThreadPoolExecutor(max_workers=4) as pool:
        return list(pool.map(lambda job: _run(*job), jobs))


def _in_process(args: list[str], cwd: Path, cache: Path | None, capsys, monkeypatch) -> subprocess.CompletedProcess[str]:
    """``acvf derive ARGS`` through ``cli.main`` in ``cwd`` (with ``cache`` as the cache folder when given): code and output."""
    capsys.readouterr()
    with monkeypatch.context() as patch:
        patch.chdir(cwd)
        patch.delenv("ACVF_DEBUG", raising=False)
        if cache is not None:
            patch.setenv("ACVF_CACHE_DIR", str(cache))
        code = main(["derive", *args])
    out = capsys.readouterr()
    return subprocess.CompletedProcess(["acvf", "derive", *args], code, out.out, out.err)


PAPER_PARABOLA = "0.008*x**2"

#: Hostile texts run as their own process: their harm (a shell command) or their noise (a warning on stderr) is a process's.
HOSTILE_IN_A_PROCESS = ("import", "warning-only")


def _hostile_case(root: Path, index: int, name: str) -> dict:
    """The folders of hostile case ``index``: alternately an existing --out (holding a file that must stay) and a new one."""
    text = HOSTILE[name]
    cwd = root / f"hostile-{name}"
    cwd.mkdir()
    existing = index % 2 == 0
    out = cwd / ("existing" if existing else "new")
    if existing:
        out.mkdir()
        (out / "keep.txt").write_text("untouched")
    args = ["--path", text, "--out", str(out)] + (["--json"] if index % 3 == 0 else [])
    return {"args": args, "cwd": cwd, "out": out, "existing": existing, "cache": root / f"cache-hostile-{name}"}


@pytest.fixture(scope="module")
def runs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, dict]:
    """The ``acvf derive`` processes of this module, run once and concurrently, each with a cache folder of its own."""
    root = tmp_path_factory.mktemp("cli")
    cases: dict[str, dict] = {
        "seed-1": {"args": ["--path", PAPER_PARABOLA, "--out", str(root / "seed-1"), "--json"], "seed": "1"},
        "seed-4242": {"args": ["--path", PAPER_PARABOLA, "--out", str(root / "seed-4242")], "seed": "4242"},
    }
    for i, name in enumerate(HOSTILE):
        if name in HOSTILE_IN_A_PROCESS:
            cases[f"hostile-{name}"] = _hostile_case(root, i, name)
    for name, case in cases.items():
        case.setdefault("cache", root / f"cache-{name}")
    jobs = [(case["args"], case.get("cwd", root), case["cache"], case.get("seed", "0")) for case in cases.values()]
    for case, run in zip(cases.values(), _parallel(jobs), strict=True):
        case.update(run=run, root=root)
    return cases


def test_writes_the_four_files_and_json(runs: dict[str, dict]) -> None:
    run = runs["seed-1"]["run"]
    assert run.returncode == 0, run.stderr
    payload = json.loads(run.stdout)
    assert payload["path"] == PAPER_PARABOLA and payload["law"] == "proposed"
    assert sorted(Path(p).name for p in payload["files"]) == sorted(FILES)
    assert {"e", "e_dot", "chi_t", "chi_t_dot", "chi_d", "ddelta_de", "chi_d_dot", "chi_c_sign", "chi_c", "v1dot_manifold", "vdot"} <= set(
        payload["terms"]
    )
    assert payload["parameters"] == {"k": 0.12, "eta": 1.0, "eps": 1.0, "alpha": 1.0}
    out = runs["seed-1"]["root"] / "seed-1"
    for name in FILES:
        assert (out / name).stat().st_size > 0
    assert sorted(p.name for p in out.iterdir()) == sorted(FILES)  # no temporary files left behind


def test_output_is_byte_identical_across_hash_seeds(runs: dict[str, dict]) -> None:
    root = runs["seed-1"]["root"]
    assert runs["seed-4242"]["run"].returncode == 0, runs["seed-4242"]["run"].stderr
    for name in FILES:
        first, second = (root / "seed-1" / name).read_bytes(), (root / "seed-4242" / name).read_bytes()
        assert first == second, name
        if name.endswith(".csv"):  # data: a header row of names, no prose
            continue
        head = first.decode()[:1500]
        assert PAPER_PARABOLA in head, name  # the header names the source expression,
        assert "proposed" in head, name  # the law
        assert f"acvf_design {__version__}" in head, name  # and the version
        assert "do not edit" in head, name


def test_a_path_family_in_ned_float_with_a_prefix(tmp_path: Path, capsys, monkeypatch) -> None:
    family = ["--path", "A*sin(w*x)", "--path-param", "A=10", "--path-param", "w=0.05", "--frame", "NED", "--precision", "float"]
    cases = {
        "family": family + ["--prefix", "fam", "--bank-limit", "30", "--out", str(tmp_path / "family"), "--json"],
        "family-unknown-name": ["--path", "A*sin(B*x)", "--path-param", "A=10", "--out", str(tmp_path / "never-family")],
        "family-bad-value": ["--path", "A*x", "--path-param", "A=ten"],
    }
    runs = {name: {"run": _in_process(args, tmp_path, None, capsys, monkeypatch)} for name, args in cases.items()}
    run = runs["family"]["run"]
    assert run.returncode == 0, run.stderr
    payload = json.loads(run.stdout)
    assert payload["path_parameters"] == {"A": 10.0, "w": 0.05} and payload["frame"] == "ned" and payload["prefix"] == "fam"
    out = tmp_path / "family"
    header = (out / "fam_guidance.h").read_text()
    assert "#ifndef FAM_H" in header and "float k, eta, eps, alpha, A, w, bank_limit; } fam_params;" in header
    assert "unsigned fam_command(float north, float east, float course, float v_g, float v_a, float wind_n, float wind_e," in header
    code = "\n".join(line for line in (out / "fam_guidance.c").read_text().splitlines() if not line.startswith(("/*", " *")))
    assert "sinf(" in code and not re.search(r"\b(sin|cos|atan|atan2|sqrt|exp|expm1|fabs|asin|fmin|fmax)\(", code)  # float libm only
    for name in ("family-unknown-name", "family-bad-value"):
        bad = runs[name]["run"]
        assert bad.returncode == 2 and bad.stderr.count("\n") == 1 and bad.stderr.startswith("acvf: error:"), bad.stderr
    assert "unknown name 'B'" in runs["family-unknown-name"]["run"].stderr
    assert not (tmp_path / "never-family").exists()


def test_a_path_starting_with_minus_is_an_option_value(tmp_path: Path, capsys, monkeypatch) -> None:
    run = _in_process(["--path", "-0.008*x**2", "--out", str(tmp_path / "minus")], tmp_path, None, capsys, monkeypatch)
    assert run.returncode == 0, run.stderr
    assert "-0.008*x**2" in (tmp_path / "minus" / "guidance.py").read_text()


HOSTILE = {
    "import": "__import__('os').system('touch pwned')",
    "attribute": "x.__class__.__bases__",
    "lambda": "(lambda: __import__('os'))()",
    "string": "'rm -rf /'",
    "exec": 'exec(\'open("pwned", "w")\')',
    "unknown-names": "y + q",
    "unbalanced": "(x + 1",
    "empty": "",
    "20kB": "x+" * 10_000 + "x",
    "huge-exponent": "9**9**9",
    "deep-nesting": "sin(" * 80 + "x" + ")" * 80,
    "non-ascii": "x·sin(x)²",
    "warning-only": "1if x else 2",
}


@pytest.mark.parametrize("name", list(HOSTILE))
def test_hostile_text_is_refused_cleanly(name: str, runs: dict[str, dict], tmp_path: Path, capsys, monkeypatch) -> None:
    if name in HOSTILE_IN_A_PROCESS:
        case = runs[f"hostile-{name}"]
    else:
        case = _hostile_case(tmp_path, list(HOSTILE).index(name), name)
        case["run"] = _in_process(case["args"], case["cwd"], case["cache"], capsys, monkeypatch)
    run = case["run"]
    assert run.returncode == 2, (run.returncode, run.stderr)
    lines = run.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("acvf: error: "), run.stderr
    assert "Traceback" not in run.stderr
    assert (json.loads(run.stdout)["error"] == lines[0].removeprefix("acvf: error: ")) if "--json" in case["args"] else run.stdout == ""
    # No side effect: the folder it ran in holds only what the test put there, --out is as it was.
    if case["existing"]:
        assert [p.name for p in case["out"].iterdir()] == ["keep.txt"]
        assert (case["out"] / "keep.txt").read_text() == "untouched"
        assert [p.name for p in case["cwd"].iterdir()] == ["existing"]
    else:
        assert not case["out"].exists() and list(case["cwd"].iterdir()) == []
    assert not case["cache"].exists() or not any(case["cache"].iterdir())


def test_unknown_law_and_bad_out_are_one_line_errors(tmp_path: Path, capsys, monkeypatch) -> None:
    root = tmp_path
    (root / "a-file").write_text("")
    cases = {
        "unknown-law": ["--path", PAPER_PARABOLA, "--law", "no-such-law", "--out", str(root / "never")],
        "out-is-a-file": ["--path", PAPER_PARABOLA, "--out", str(root / "a-file")],
        "out-below-a-file": ["--path", PAPER_PARABOLA, "--out", str(root / "a-file" / "below")],
    }
    runs = {name: {"run": _in_process(args, root, None, capsys, monkeypatch)} for name, args in cases.items()}
    for name in cases:
        run = runs[name]["run"]
        assert run.returncode == 2 and len(run.stderr.splitlines()) == 1 and "Traceback" not in run.stderr, (name, run.stderr)
    assert "is not one of" in runs["unknown-law"]["run"].stderr and not (root / "never").exists()
    assert "not a folder" in runs["out-is-a-file"]["run"].stderr and (root / "a-file").read_text() == ""
    assert "cannot write" in runs["out-below-a-file"]["run"].stderr
