"""``acvf bench``: the command-line contract, the figures it must report, and their internal consistency.

Speeds are not asserted (benchmark figures, not timed tests); what is asserted is that every stage
ran, that the ratios are the quotients of the figures they name, and that the compiled paths agree
with the NumPy path and the scalar baseline on the cases they timed.
"""

from __future__ import annotations

import json

import pytest

from acvf_design.codegen.compiler import compiler_available
from acvf_design.commands.cli import main
from acvf_design.studies.benchmark import PAPER_PATHS, BenchSizes, table1_starts


def _no_nan(text: str) -> dict:
    def refuse(name: str) -> None:
        raise AssertionError(f"{name} in JSON output")

    return json.loads(text, parse_constant=refuse)


@pytest.mark.skipif(not compiler_available(), reason="no C compiler on this machine")
def test_bench_quick_json_reports_every_stage(capsys):
    status = main(["bench", "--quick", "--variants", "--json"])
    captured = capsys.readouterr()
    out = _no_nan(captured.out)
    # no stage failed: a crash is recorded in "errors" (and the stage's "error"), never passed off as a figure
    assert out["errors"] == {} and status == 0, (status, out["errors"])
    sizes = BenchSizes.quick()
    assert out["quick"] is True and out["sizes"]["cases"] == sizes.cases
    # the contract's keys and the scalar-C baseline
    assert out["sim_steps_per_s"] > 0 and out["vdot_samples_per_s"] > 0
    base, generated = out["baseline"], out["generated_scalar"]
    assert base["threads"] == 1 and base["flags"] == ["-O3", "-march=native"] and "hand-written" in base["kind"]
    assert generated["flags"] == ["-O3"] and generated["vs_handwritten"] == pytest.approx(
        generated["sim_steps_per_s"] / base["sim_steps_per_s"]
    )
    assert base["rhs_evals_per_s"] == pytest.approx(4 * base["sim_steps_per_s"])
    assert out["ratios"]["sim_vs_baseline"] == pytest.approx(out["sim_steps_per_s"] / base["sim_steps_per_s"])
    assert out["ratios"]["sim_vs_generated_scalar"] == pytest.approx(out["sim_steps_per_s"] / generated["sim_steps_per_s"])
    ceiling = out["ceiling"]
    assert ceiling["value"] == ceiling["cores"] * ceiling["simd_lanes"] and ceiling["simd_lanes"] in (2, 4, 8)
    assert out["ratios"]["sim_vs_baseline_of_ceiling"] == pytest.approx(out["ratios"]["sim_vs_baseline"] / ceiling["value"])
    # the example sweep ran every case, and its scalar-C comparison is the quotient it names
    sweep = out["sweep"]
    assert sweep["cases"] == 216 and sweep["crashed"] == sweep["errors"] == 0 and out["sweep_cases_per_s"] == sweep["cases_per_s"]
    assert sweep["cases_per_s"] == pytest.approx(216 / sweep["seconds"])
    assert sweep["vs_scalar_c"] == pytest.approx(sweep["seconds"] / (sweep["rk4_steps"] / base["sim_steps_per_s"]))
    assert out["report"]["wall_s"] is None  # not timed with --quick
    # the fly sweep flew every case on JSBSim (or says why it was skipped), and its rates are the quotients they name
    fly = out["fly"]
    if fly.get("reason") is None:
        assert fly["cases"] == fly["flown"] == 2 and fly["crashed"] == fly["errors"] == 0 and out["fly_cases_per_s"] == fly["cases_per_s"]
        assert fly["cases_per_s"] == pytest.approx(2 / fly["seconds"])
        assert fly["flight_fdm_steps_per_s"] == pytest.approx(fly["flight_fdm_steps"] / fly["seconds"]) and fly["jsbsim_steps_per_s"] > 0
    else:
        assert "jsbsim" in fly["reason"] and out["fly_cases_per_s"] is None
    assert out["ratios"]["vdot_vs_baseline_rhs"] == pytest.approx(out["vdot_samples_per_s"] / base["rhs_evals_per_s"])
    assert out["sim_steps_per_s"] == pytest.approx(sizes.cases * sizes.steps / out["sim"]["wall_s"])
    assert set(out["targets"]) == {"sim_vs_baseline", "vdot_vs_baseline_rhs", "peak_memory_mb", "simulate_table1_s"}
    assert out["simulate"]["engine"] == "compiled" and out["simulate"]["control_effort"] == 342.7488841780638
    # the timed runs agree with each other
    assert base["max_rel_effort_difference_vs_kernel"] <= 1e-12 and generated["max_rel_effort_difference_vs_kernel"] <= 1e-12
    assert out["numpy"]["max_rel_effort_difference_vs_kernel"] <= 1e-12
    assert out["sim"]["max_rel_effort_difference_one_vs_all_threads"] == 0.0
    if out["numba"].get("sim_steps_per_s") is not None:
        assert out["numba"]["max_rel_effort_difference_vs_kernel"] <= 1e-12
    # the V-dot stage sampled what it says, and found a positive V-dot (Theorem 1 fails off the manifold)
    vdot = out["vdot"]
    assert vdot["samples"] == sizes.vdot_samples and vdot["nonfinite"] == 0 and vdot["max"] > 0
    assert -40.0 <= vdot["state"]["e_sample"] <= 40.0
    assert set(out["derive_s"]) == set(PAPER_PATHS)
    ocp = out["ocp"]
    assert "error" not in ocp and ocp["solver_status"] in ("Solve_Succeeded", "Solved_To_Acceptable_Level"), ocp
    assert ocp["build_plus_solve_s"] > 0 and ocp["effort_best_found"] > 0
    assert "error" not in out["memory"] and out["peak_memory_mb"] > 0, out["memory"]
    assert len(out["load_average"]["start"]) == 3
    # --variants: every build timed on the same cases, all agreeing with the scalar baseline
    assert [row["build"] for row in out["variants"]][0].startswith("scalar")
    assert all(row["steps_per_s"] > 0 and row["max_rel_effort_difference"] <= 1e-12 for row in out["variants"])
    assert out["variants"][0]["vs_baseline"] == 1.0
    # one progress line per stage on stderr
    lines = [line for line in captured.err.splitlines() if line.startswith("acvf bench: ")]
    for stage in ("derive", "sim:", "baseline:", "generated scalar", "numba:", "numpy:", "vdot:", "ocp:", "memory:", "sweep:", "fly:"):
        assert any(line.startswith(f"acvf bench: {stage}") for line in lines), stage


def test_bench_rejects_bad_threads(capsys):
    assert main(["bench", "--threads", "0"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("acvf: error: ") and "--threads" in err[0]


def test_table1_starts_are_reproducible_and_include_the_paper_start():
    a, b = table1_starts(100), table1_starts(100)
    assert (a == b).all() and tuple(a[0]) == pytest.approx((-100.0, -20.0, 1.5707963267948966))
    assert a[:, 0].min() >= -150 and a[:, 0].max() <= -50 and abs(a[:, 1]).max() <= 40


def test_bench_without_a_compiler_reports_nulls_with_the_reason(monkeypatch):
    from acvf_design.codegen import compiler
    from acvf_design.studies.benchmark import run_bench

    monkeypatch.setenv("ACVF_CC", "")
    compiler.toolchain.cache_clear()
    try:
        out = run_bench(quick=True)
    finally:
        monkeypatch.undo()
        compiler.toolchain.cache_clear()
    assert out["sim_steps_per_s"] is None and out["vdot_samples_per_s"] is None
    assert "no C compiler" in out["reason"] and out["memory"]["peak_mb"] is None
    assert set(out["derive_s"]) == set(PAPER_PATHS) and out["errors"] == {}


@pytest.mark.skipif(not compiler_available(), reason="no C compiler on this machine")
def test_a_failing_ocp_stage_is_recorded_as_an_error(monkeypatch, capsys):
    """The OCP stage's crash is caught (the rest of the bench still runs) but named in ``errors`` and the summary."""
    from acvf_design.analysis import ocp
    from acvf_design.studies import benchmark
    from acvf_design.studies.benchmark import run_bench, summary

    def boom(**kwargs):
        raise RuntimeError("IPOPT exploded")

    monkeypatch.setattr(ocp, "ocp_benchmark", boom)
    out = run_bench(quick=True)
    message = "ocp_benchmark failed: RuntimeError: IPOPT exploded"
    assert out["ocp"] == {"build_plus_solve_s": None, "error": message} and out["errors"] == {"ocp": message}
    assert out["sim_steps_per_s"] > 0 and out["vdot_samples_per_s"] > 0
    assert f"FAILED ocp: {message}" in summary(out)
    # the command prints the figures it has and exits 1
    monkeypatch.setattr(benchmark, "run_bench", lambda **kwargs: out)
    assert main(["bench", "--quick", "--json"]) == 1
    captured = capsys.readouterr()
    assert _no_nan(captured.out)["errors"] == {"ocp": message}
    assert captured.err.strip().splitlines()[-1] == "acvf: 1 bench stage(s) failed: ocp"


def test_the_fly_stage_is_skipped_with_its_reason_without_jsbsim(monkeypatch):
    import importlib.util

    from acvf_design.sweep.bench import fly_benchmark

    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *a: None if name == "jsbsim" else real(name, *a))
    assert fly_benchmark(quick=True) == {"cases_per_s": None, "reason": "jsbsim is not installed (pip install jsbsim)"}
