"""A closed curve: the proposed law on a circle given as a level set, flown counter-clockwise and clockwise.

Run from the repository root::

    python studies/closed_curve.py                     # circle of radius 50 m, 30 s
    python studies/closed_curve.py --radius 80 --duration 10
    python studies/closed_curve.py --plot circle.png

Other curves: ``implicit: PHI`` for any level set φ(x, y) = 0, ``parametric: X(t), Y(t); t in [a, b]`` for a parametric
one (``acvf study general_curves`` flies four of them, with the checks the report shows).
"""

from __future__ import annotations

import argparse
import math

import acvf_design as acvf


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--radius", type=float, default=50.0, help="circle radius (m)")
    parser.add_argument("--duration", type=float, default=30.0, help="horizon in s")
    parser.add_argument("--plot", default=None, help="also write the two trajectories to this PNG file")
    args = parser.parse_args(argv)

    curve = f"implicit: x**2 + y**2 - {args.radius**2:g}"
    model = acvf.Model(airspeed=10.0, wind_speed=5.0, wind_direction=math.radians(30.0))
    start = (0.0, 1.6 * args.radius, 0.0)  # outside the circle, flying toward +x

    runs = []
    for direction in ("ccw", "cw"):
        spec = acvf.parse_path(curve, direction=direction)
        run = acvf.simulate(spec, "proposed", start, model, duration=args.duration)
        print(f"{direction}: {run}")
        runs.append(run)

    if args.plot:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(6, 6))
        theta = [2 * math.pi * i / 400 for i in range(401)]
        ax.plot([args.radius * math.cos(t) for t in theta], [args.radius * math.sin(t) for t in theta], "k--", lw=1, label="path")
        for run, direction in zip(runs, ("ccw", "cw"), strict=True):
            ax.plot(run.history["x"], run.history["y"], label=direction)
        ax.set(xlabel="x (m)", ylabel="y (m)", aspect="equal")
        ax.legend()
        fig.savefig(args.plot, dpi=120)
        print(f"wrote {args.plot}")


if __name__ == "__main__":
    main()
