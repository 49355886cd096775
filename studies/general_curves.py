"""General curves: the proposed law on a circle, an ellipse, a Cassini oval and a figure-eight, and the checks on curves.

Thin script: the study is :func:`acvf_design.studies.catalog.run_study` ("general_curves"); this writes its figures and
data files (JSON, CSV) into --out. Run: `python studies/general_curves.py --out results/` (--duration for a short run).
"""

from __future__ import annotations

import sys

from acvf_design.studies.catalog import study_main

if __name__ == "__main__":
    sys.exit(study_main("general_curves"))
