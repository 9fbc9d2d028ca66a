"""Perception speed: stereo measurements with exact refraction, and rendered eye images.

Prints, in one run: us per insect measurement for 4096 envs x 8 insects per call (noise, quantization and
visibility included) and us per env for both 64x64 eye images of 1024 envs, with the perception targets
(0.5 us per insect measurement, 20 us per env) and a no-refraction pinhole run as the reference for what the
refraction solve costs. Run: `.venv/bin/python benchmarks/bench_vision.py`.
"""

from __future__ import annotations

import numpy as np
from timing import best_of

from envs.world import EyeParams, WorldParams, measure, render_eyes, spawn


def main() -> None:
    world = WorldParams(n_insects=(8, 8), max_insects=8, speed=(0.0, 0.2))
    eye = EyeParams(pixel_noise=0.5, quantize=True)
    rng = np.random.default_rng(0)
    B = 4096
    insects = spawn(rng, world, B)
    head = np.stack([rng.uniform(-0.5, 0.5, B), rng.uniform(-0.5, 0.5, B),
                     rng.uniform(*world.body_depth, B) + 0.10], axis=-1)
    t_meas = best_of(lambda: measure(rng, head, insects, world, eye), 10) / (B * 8)
    flat = world.replace(refraction=False)
    t_flat = best_of(lambda: measure(rng, head, insects, flat, eye), 10) / (B * 8)
    Bi = 1024
    sub = insects._replace(pos=insects.pos[:Bi], vel=insects.vel[:Bi], alive=insects.alive[:Bi],
                           n_spawned=insects.n_spawned[:Bi])
    t_img = best_of(lambda: render_eyes(head[:Bi], sub, world, eye), 10) / Bi
    print(f"{'measure':52s} {'figure':>10s} {'target':>8s}")
    print(f"{'stereo + refraction, 4096 envs x 8 insects (us/insect)':52s} {t_meas * 1e6:10.3f} {0.5:8.2f}")
    print(f"{'  reference: no refraction (us/insect)':52s} {t_flat * 1e6:10.3f}")
    print(f"{'eye images 2 x 64x64, 1024 envs (us/env)':52s} {t_img * 1e6:10.3f} {20.0:8.2f}")
    print(f"ratio measurement / target: {t_meas / 0.5e-6:.2f}; refraction / no refraction: "
          f"{t_meas / t_flat:.2f}; images / target: {t_img / 20e-6:.2f}")


if __name__ == "__main__":
    main()
