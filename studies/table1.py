"""Table I of the paper with the public API: its three laws on its sinusoid, beside the published numbers.

Run from the repository root::

    python studies/table1.py                      # the paper's 15 s horizon (a few seconds)
    python studies/table1.py --duration 2         # a quick look
    python studies/table1.py --plot table1.png    # and the four-panel figure of the runs

The study behind the report's Table I, with its figures and data files, is ``acvf study table1 --out DIR``.
"""

from __future__ import annotations

import argparse

import acvf_design as acvf


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=None, help="horizon in s (default: the scenario's 15 s)")
    parser.add_argument("--plot", default=None, help="also write the figure of the runs to this PNG file")
    args = parser.parse_args(argv)

    # "table1" is a shipped scenario: the path, the start, the wind and the paper's published numbers
    comparison = acvf.compare("table1", ["proposed", "nelson", "arcsine"], duration=args.duration)
    print(comparison.table())

    if args.plot:
        import matplotlib

        matplotlib.use("Agg")  # write the figure to a file, no window
        comparison.plot().savefig(args.plot, dpi=120)
        print(f"wrote {args.plot}")


if __name__ == "__main__":
    main()
