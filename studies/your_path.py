"""Your own path y = f(x): parse it once, fly a few laws from one start in a steady wind, compare the numbers.

Run from the repository root::

    python studies/your_path.py                                   # y = 0.01 x², 20 s
    python studies/your_path.py --path "20*tanh(0.02*x)" --laws proposed,lqr,npfg
    python studies/your_path.py --duration 5 --plot runs.png

Every law name is listed by ``acvf laws``; the same runs from the command line are ``acvf simulate``.
"""

from __future__ import annotations

import argparse
import math

import acvf_design as acvf


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--path", default="0.01*x**2", help="the path y = f(x), an expression in x (m)")
    parser.add_argument("--laws", default="proposed,nelson,gvf", help="comma-separated law names")
    parser.add_argument("--duration", type=float, default=20.0, help="horizon in s")
    parser.add_argument("--plot", default=None, help="also write the error of every run to this PNG file")
    args = parser.parse_args(argv)

    spec = acvf.parse_path(args.path)  # checked and parsed once, reused by every run
    model = acvf.Model(airspeed=10.0, wind_speed=4.0, wind_direction=math.radians(45.0))
    start = (-80.0, 30.0, math.radians(0.0))  # x, y in m; the course in radians

    runs = []
    print(f"{'law':<10} {'settled':>8} {'settling (s)':>13} {'effort (m²/s³)':>15} {'peak |a_u| (m/s²)':>18}")
    for law in args.laws.split(","):
        run = acvf.simulate(spec, law.strip(), start, model, duration=args.duration)
        m = run.metrics
        settling = f"{m.settling_time_s:.2f}" if m.settling_time_s is not None else "—"
        print(f"{law:<10} {str(m.settled):>8} {settling:>13} {m.control_effort:>15.1f} {m.peak_accel:>18.2f}")
        runs.append(run)

    if args.plot:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(8, 4))
        for run in runs:
            ax.plot(run.history["t"], run.history["e"], label=run.law)
        ax.set(xlabel="t (s)", ylabel="path error e (m)", title=f"y = {args.path}")
        ax.grid(True, alpha=0.3)
        ax.legend()
        fig.savefig(args.plot, dpi=120)
        print(f"wrote {args.plot}")


if __name__ == "__main__":
    main()
