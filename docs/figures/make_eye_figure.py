"""Draw docs/figures/eyes.png: both eye images (64x64, scaled 4x) of five insects above the creature.

Run: `.venv/bin/python docs/figures/make_eye_figure.py`.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from PIL import Image

from envs.world import EyeParams, WorldParams, render_eyes, spawn


def main() -> None:
    world = WorldParams(n_insects=(5, 5), max_insects=5, arena_half_width=0.15)
    insects = spawn(np.random.default_rng(2), world, 1)
    img = render_eyes(np.array([[0.0, 0.0, -0.06]]), insects, world, EyeParams())[0]
    both = np.concatenate([img[0], np.full((img.shape[1], 4), 255, np.uint8), img[1]], axis=1)
    out = Path(__file__).with_name("eyes.png")
    Image.fromarray(both).resize((both.shape[1] * 4, both.shape[0] * 4), Image.NEAREST).save(out)
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
