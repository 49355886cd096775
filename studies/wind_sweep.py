"""A small study of your own: the proposed law on Table I from one start, in winds of several speeds and directions.

Run from the repository root::

    python studies/wind_sweep.py                    # 0-8 m/s toward 0°, 90°, 180°, 270°, 20 s each
    python studies/wind_sweep.py --duration 5

The report's Monte Carlo of every law over many starts and these winds is ``acvf study montecarlo_laws --out DIR``.
"""

from __future__ import annotations

import argparse
import math

import acvf_design as acvf


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=20.0, help="horizon of each run in s")
    args = parser.parse_args(argv)

    scenario = acvf.load_scenario("table1")  # its path, start and airspeed; the wind is ours
    spec = acvf.parse_path(scenario.path)
    directions = (0.0, 90.0, 180.0, 270.0)
    print("settling time (s) of the proposed law; — = not settled within the horizon")
    print(f"{'wind (m/s)':>10} " + " ".join(f"toward {d:>4g}°" for d in directions))
    for speed in (0.0, 4.0, 8.0):
        cells = []
        for direction in directions:
            model = acvf.Model(airspeed=scenario.model.airspeed, wind_speed=speed, wind_direction=math.radians(direction))
            m = acvf.simulate(spec, "proposed", scenario.start, model, duration=args.duration).metrics
            cells.append(f"{m.settling_time_s:>12.2f}" if m.settling_time_s is not None else f"{'—':>12}")
        print(f"{speed:>10g} " + " ".join(cells))


if __name__ == "__main__":
    main()
