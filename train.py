"""AmphibianHunt main job.

Until the hunting env and training loop land (issues 4 and 6), this runs the creature-model demo: it prints
the model and simulates a scripted tongue strike at an insect above the water.
"""

from __future__ import annotations

import argparse
import sys

import numpy as np


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--insect", type=float, nargs=3, default=[0.05, -0.03, 0.04], metavar=("X", "Y", "Z"),
                    help="insect position in metres (world frame, water surface at z = 0)")
    args = ap.parse_args(argv)
    from envs.creature import CreatureModel
    from envs.creature.demo import describe, strike

    target = np.array(args.insect)
    if target[2] <= 0:
        print("train.py: error: --insect Z must be above the water surface (> 0)", file=sys.stderr)
        return 2
    model = CreatureModel()
    print(model)
    print(describe(model))
    try:
        log = strike(model, target)
    except ValueError as exc:
        print(f"train.py: error: {exc}", file=sys.stderr)
        return 2
    print(f"\nscripted strike at insect {target.tolist()} m:")
    for k in [*range(0, len(log["t"]), 15), len(log["t"]) - 1]:
        tip = log["tip"][k]
        print(f"  t = {log['t'][k]:5.2f} s  tip = ({tip[0]:+.3f}, {tip[1]:+.3f}, {tip[2]:+.3f}) m")
    print(f"final miss distance {log['miss_distance'] * 1000:.1f} mm "
          f"(capture radius 10 mm: {'caught' if log['miss_distance'] < 0.01 else 'missed'}), "
          f"tongue out {log['q'][-1][6] * 100:.1f} cm, actuator work {log['energy_in']:.3f} J")
    return 0


if __name__ == "__main__":
    sys.exit(main())
