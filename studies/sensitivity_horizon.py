"""The Table I effort against the integration horizon, and the horizon that would match each published effort.

Thin script: the study is :func:`acvf_design.studies.catalog.run_study` ("sensitivity_horizon"); this writes its figures and
data files (JSON, CSV) into --out. Run: `python studies/sensitivity_horizon.py --out results/` (--duration for a short run).
"""

from __future__ import annotations

import sys

from acvf_design.studies.catalog import study_main

if __name__ == "__main__":
    sys.exit(study_main("sensitivity_horizon"))
