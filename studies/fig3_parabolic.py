"""Fig. 3: the proposed law on the parabola y = 0.008 x^2 from the paper's two starts.

Thin script: the study is :func:`acvf_design.studies.catalog.run_study` ("fig3_parabolic"); this writes its figures and
data files (JSON, CSV) into --out. Run: `python studies/fig3_parabolic.py --out results/` (--duration for a short run).
"""

from __future__ import annotations

import sys

from acvf_design.studies.catalog import study_main

if __name__ == "__main__":
    sys.exit(study_main("fig3_parabolic"))
