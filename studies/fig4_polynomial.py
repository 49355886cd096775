"""Fig. 4: the proposed law on the cubic y = 0.0005 x^3 - 0.05 x^2 + 0.5 x from the paper's two starts.

Thin script: the study is :func:`acvf_design.studies.catalog.run_study` ("fig4_polynomial"); this writes its figures and
data files (JSON, CSV) into --out. Run: `python studies/fig4_polynomial.py --out results/` (--duration for a short run).
"""

from __future__ import annotations

import sys

from acvf_design.studies.catalog import study_main

if __name__ == "__main__":
    sys.exit(study_main("fig4_polynomial"))
