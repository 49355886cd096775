"""Shared test settings.

- Figures are drawn with matplotlib's non-interactive Agg backend unless ``MPLBACKEND`` says otherwise:
  the library never chooses a backend, so without this a test run on a desktop would pick an
  interactive one.
- Tests that take more than about 10 s are marked ``@pytest.mark.slow`` (the marker is registered in
  ``pyproject.toml``). They run by default and in CI; ``pytest -m "not slow"`` leaves them out.
"""

from __future__ import annotations

import os

os.environ.setdefault("MPLBACKEND", "Agg")
