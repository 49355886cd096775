"""What a RECONSTRUCTION of the arcsine field [19] can give: other arguments and (eta, eps) beside 4.63 s / 1121.1.

Thin script: the study is :func:`acvf_design.studies.catalog.run_study` ("sensitivity_arcsine"); this writes its figures and
data files (JSON, CSV) into --out. Run: `python studies/sensitivity_arcsine.py --out results/` (--duration for a short run).
"""

from __future__ import annotations

import sys

from acvf_design.studies.catalog import study_main

if __name__ == "__main__":
    sys.exit(study_main("sensitivity_arcsine"))
