"""Stability sweep: maps over (k, η) and over (wind speed, wind direction) of settled fraction, worst settling time, max V̇.

Thin script: the study is :func:`acvf_design.sweep.stability_map.stability_maps`; it runs (or resumes from --store)
two grid sweeps, each cell flying Sobol starts and sampling Theorem 1's composite V̇, and this script
writes the figure and the data (JSON) into --out. Run:

    python studies/stability_sweep.py --out results/            # full grids (5 x 5 and 4 x 4)
    python studies/stability_sweep.py --out results/ --small    # 3 x 3 grids, fewer starts (for the report)
"""

from __future__ import annotations

import argparse
import io
import json
import sys
from pathlib import Path

from acvf_design.fileio import atomic_write_bytes, atomic_write_text
from acvf_design.sweep.stability_map import stability_maps


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("results"), help="folder for stability_sweep.json and .png")
    parser.add_argument("--store", type=Path, default=None, help="SQLite store (default OUT/stability_sweep.sqlite; reruns resume)")
    parser.add_argument("--small", action="store_true", help="3 x 3 grids and 8 starts per cell")
    parser.add_argument("--scheduler", default=None, help="Dask scheduler address (default: local processes)")
    parser.add_argument("--workers", type=int, default=2, help="local worker processes")
    args = parser.parse_args(argv)
    if args.small:
        grids = {
            "k_values": (0.06, 0.12, 0.24),
            "eta_values": (0.5, 1.0, 2.0),
            "wind_speeds": (0.0, 5.0, 8.0),
            "wind_directions_deg": (0.0, 90.0, 180.0),
        }
        starts = 8
    else:
        grids = {
            "k_values": (0.03, 0.06, 0.12, 0.24, 0.48),
            "eta_values": (0.25, 0.5, 1.0, 2.0, 4.0),
            "wind_speeds": (0.0, 2.5, 5.0, 8.0),
            "wind_directions_deg": (0.0, 90.0, 180.0, 270.0),
        }
        starts = 16
    store = args.store or args.out / "stability_sweep.sqlite"
    maps = stability_maps(store, starts=starts, scheduler=args.scheduler, workers=args.workers, progress=True, **grids)
    atomic_write_text(args.out / "stability_sweep.json", json.dumps(maps.to_dict(), indent=2, allow_nan=False) + "\n")
    buffer = io.BytesIO()
    maps.plot().savefig(buffer, format="png", dpi=110)
    atomic_write_bytes(args.out / "stability_sweep.png", buffer.getvalue())
    print(f"wrote {args.out / 'stability_sweep.json'} and {args.out / 'stability_sweep.png'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
