"""Draw docs/figures/strike.png: a side view (world x-z) of the scripted strike from `make run`.

Run: `.venv/bin/python docs/figures/make_strike_figure.py`.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw

from envs.creature import CreatureModel
from envs.creature.demo import strike
from envs.creature.dh import frame_transforms
from envs.creature.table import CREATURE_DH

W, H, SCALE = 640, 420, 1400.0  # pixels, pixels per metre
ORIGIN = np.array([W / 2 - 40, 150])  # pixel of world (x=0, z=0)


def px(x: float, z: float) -> tuple[float, float]:
    return float(ORIGIN[0] + SCALE * x), float(ORIGIN[1] - SCALE * z)


def main() -> None:
    model = CreatureModel()
    target = np.array([0.05, -0.03, 0.04])
    log = strike(model, target)
    p = model.params
    values = {"a4": p.a4}
    img = Image.new("RGB", (W, H), (205, 228, 250))
    d = ImageDraw.Draw(img)
    d.rectangle([0, ORIGIN[1], W, H], fill=(40, 96, 150))  # water below z = 0
    d.line([0, ORIGIN[1], W, ORIGIN[1]], fill=(240, 250, 255), width=2)
    d.text((8, ORIGIN[1] + 6), "water surface z = 0", fill=(235, 245, 255))
    d.text((8, 8), "AmphibianHunt: scripted strike (side view, world x-z)", fill=(20, 30, 60))
    frames = [len(log["q"]) - 1 - k for k in (14, 10, 6, 3, 0)]
    for n, k in enumerate(frames):
        q = log["q"][k]
        T = frame_transforms(CREATURE_DH, q, values)
        pts = [T[i, :3, 3] for i in (2, 3, 5, 7)]  # body centre, head joint, jaw tip, tongue tip
        shade = 120 + 27 * n
        body = px(pts[0][0], pts[0][2])
        r = 0.04 * SCALE
        d.ellipse([body[0] - r, body[1] - r, body[0] + r, body[1] + r], outline=(shade, 200, 90),
                  fill=(60, 140, 70) if n == len(frames) - 1 else None, width=2)
        chain = [px(pt[0], pt[2]) for pt in pts]
        d.line(chain, fill=(230, 90, 110) if n == len(frames) - 1 else (shade, 120, 140), width=3)
    ex, ez = px(target[0], target[2])
    d.ellipse([ex - 5, ez - 5, ex + 5, ez + 5], fill=(20, 20, 20))
    d.text((ex + 8, ez - 14), "insect", fill=(20, 20, 20))
    d.text((8, H - 20), f"miss distance {log['miss_distance'] * 1000:.1f} mm, tongue "
           f"{log['q'][-1][6] * 100:.1f} cm of 15 cm", fill=(235, 245, 255))
    out = Path(__file__).with_name("strike.png")
    img.save(out)
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
