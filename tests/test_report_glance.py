"""The "At a glance" block: every sentence is computed from the other sections' results, never fixed."""

from __future__ import annotations

import copy
from types import SimpleNamespace

from acvf_design.report import glance
from acvf_design.report.section import Section

RESULTS = {
    "tuned": {
        "status": "ok",
        "bank_limit_deg": 45.0,
        "summary": {
            "table1": {
                "settle_by_s": 6.0,
                "cheapest_law": "nelson",
                "cheapest_effort": 307.6,
                "cheapest_over_best_found": 1.023,
                "runner_up_law": "npfg",
                "runner_up_effort": 310.5,
                "margin_over_runner_up": 0.0094,
                "spread_over_cheapest": 0.18,
                "laws_meeting": 5,
                "laws": 5,
            }
        },
    },
    "reproduction": {
        "status": "ok",
        "table1": {
            "laws": {
                "proposed": {"settling_time_s": {"paper": 4.24, "toolkit": 4.248, "reproduces": True}, "control_effort": {"paper": 342.5, "toolkit": 342.7, "reproduces": True}},
                "nelson": {"settling_time_s": {"paper": 4.1, "toolkit": 4.108, "reproduces": True}, "control_effort": {"paper": 1560.8, "toolkit": 371.5, "reproduces": False}},
                "arcsine": {"reconstruction": True, "settling_time_s": {"paper": 4.3, "toolkit": 4.25, "reproduces": False}},
            }
        },
    },
    "optimality": {"status": "ok", "table1": {"laws": [{"law": "proposed", "settling_time_s": 4.248, "control_effort": 342.7, "bound_at_settling": 300.9, "effort_over_best_found": 1.139}]}},
    "stability": {
        "status": "ok",
        "summary": {
            "cases": 4,
            "cascade": {"certified": 4},
            "manifold": {"certified": 4},
            "reaching": {"certified": 3},
            "composite": {"counterexample": 4},
            "runs_from_counterexample": 4,
            "runs_from_counterexample_settled": 4,
        },
    },
    "montecarlo_laws": {
        "status": "ok",
        "models": {
            "paper": {
                "label": "the paper's model",
                "extended_horizon_s": 60.0,
                "runs": [
                    {"law": "proposed", "wind": {"label": "8 m/s toward 90°"}, "settled": 13, "starts": 16, "unsettled": 3, "classes": {"slow": 3}, "latest_extended_settling_s": 29.6, "tail_time_constant_s": 4.0},
                    {"law": "nelson", "wind": {"label": "8 m/s toward 90°"}, "settled": 10, "starts": 16, "unsettled": 6, "classes": {"slow": 6}},
                ],
            }
        },
    },
    "sixdof": {
        "status": "ok",
        "table1": {
            "carry_over": {"statement": "5 of 9 laws settle to ±2 m in both models."},
            "prediction": {
                "target_met": True,
                "bands": {
                    "2m": {
                        "predicted": {"spearman": 0.93, "within": ["proposed", "nelson", "arcsine", "npfg", "lqr"], "settled_airframe": ["proposed", "nelson", "arcsine", "npfg", "lqr"]},
                        "kinematic": {"spearman": 0.8, "within": ["proposed", "arcsine", "lqr"], "settled_airframe": ["proposed", "nelson", "arcsine", "npfg", "lqr"]},
                    }
                },
            },
        },
    },
    "wind_envelope": {
        "status": "ok",
        "findings": {
            "groups": [{"ratio": 0.9, "laws": "proposed, arcsine, npfg"}, {"ratio": 0.25, "laws": "gvf"}],
            "unholdable": {"winds": 10, "of": 36, "from_ratio": 1.0},
        },
    },
}


def _texts(results: dict) -> tuple[list[str], Section]:
    sec = Section("glance", "At a glance", figures_dir=None)  # type: ignore[arg-type]
    glance.build(SimpleNamespace(results=results), sec)
    out = []
    for block in sec.blocks:
        if block.kind in ("p", "finding", "warning", "note"):
            out.append("".join(f if isinstance(f, str) else f.text for f in block.content))
    return out, sec


def test_every_sentence_comes_from_the_numbers_it_quotes():
    texts, sec = _texts(RESULTS)
    page = "\n".join(texts)
    assert "Table I, every law tuned the same way (settled by 6 s, bank within 45°): the cheapest is nelson at 307.6 m²/s³" in page
    assert "1.02×" in page and "next npfg" in page
    assert "3 of 4 published numbers" in page and "nelson control effort (paper 1560.8, here 371.5)" in page  # arcsine is a reconstruction
    assert "at least 1.14× the true optimum" in page
    assert "reaching condition proven on 3" in page and "fails on 4" in page
    assert "13 of 16 in 8 m/s toward 90°" in page and "settles by 29.6 s: slow, not unstable" in page and "4.0 s" in page
    assert "5 of 9 laws settle" in page
    assert "meets the target" in page and "Spearman ρ 0.93 (kinematic model 0.80); 5 of 5 laws" in page and "(kinematic 3)" in page
    assert "up to w/v_a = 0.9 for proposed, arcsine, npfg; up to w/v_a = 0.25 for gvf" in page and "in 10 of the 36 winds" in page
    # every quoted number is stored in the block's own data, with the section it came from
    assert sec.value(["tuned", "table1", "source"]) == "tuned.summary.table1"
    assert sec.value(["falls_short", "paper", "winds", 0, "settled"]) == 13


def test_other_numbers_give_other_sentences_and_missing_sections_are_named():
    changed = copy.deepcopy(RESULTS)
    changed["tuned"]["summary"]["table1"].update(cheapest_law="gvf", cheapest_effort=250.0)
    changed["montecarlo_laws"]["models"]["paper"]["runs"][0].update(classes={"slow": 1}, unsettled=3)
    del changed["sixdof"]
    changed["stability"]["status"] = "failed"
    changed["wind_envelope"]["findings"]["groups"] = [{"ratio": 0.5, "laws": "l1"}]
    texts, sec = _texts(changed)
    page = "\n".join(texts)
    assert "the cheapest is gvf at 250.0 m²/s³" in page
    assert "slow, not unstable" not in page and "some do not settle by 60 s" in page
    assert "Stability, on" not in page and "On a 6-DoF airframe" not in page and "predict the airframe" not in page
    assert "up to w/v_a = 0.5 for l1; from w = v_a up" in page
    assert sec.value(["sections_missing"]) == ["stability", "sixdof"]
