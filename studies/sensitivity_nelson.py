"""Why Nelson's published effort (1560.8) does not reproduce: kappa and eps over a grid, at dt and dt/2.

Thin script: the study is :func:`acvf_design.studies.catalog.run_study` ("sensitivity_nelson"); this writes its figures and
data files (JSON, CSV) into --out. Run: `python studies/sensitivity_nelson.py --out results/` (--duration for a short run).
"""

from __future__ import annotations

import sys

from acvf_design.studies.catalog import study_main

if __name__ == "__main__":
    sys.exit(study_main("sensitivity_nelson"))
