"""The Table I effort under a_u = v_g*chi_dot, v_g*chi_tilde (the paper's section IV text) and v_a*chi_dot.

Thin script: the study is :func:`acvf_design.studies.catalog.run_study` ("sensitivity_effort_definition"); this writes its figures and
data files (JSON, CSV) into --out. Run: `python studies/sensitivity_effort_definition.py --out results/` (--duration for a short run).
"""

from __future__ import annotations

import sys

from acvf_design.studies.catalog import study_main

if __name__ == "__main__":
    sys.exit(study_main("sensitivity_effort_definition"))
