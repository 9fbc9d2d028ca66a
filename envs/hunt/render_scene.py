"""Frames of the 3D scene for `render_mode="rgb_array"` / `"human"`: software-drawn, so headless works.

A pinhole camera behind and above the creature (following its body) sees the water surface as a
translucent sheet over the arena, the body, the jaw and tongue chain, both eyes and the insects (and, with a
current, the water's velocity at the body as an arrow; floating debris as brown specks); both eye images are
inset in the top-right corner.
"""

from __future__ import annotations

import numpy as np
from PIL import Image, ImageDraw

from envs.creature.dh import frame_transforms
from envs.creature.table import CREATURE_DH
from envs.world import InsectState, eye_positions, head_position, render_eyes
from envs.world.current import current_at

W, H = 480, 360
F = 420.0  # camera focal length, px
SKY, WATER, SURFACE = (196, 222, 245), (34, 84, 132), (150, 200, 235, 90)


def _camera(target: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    eye = target + np.array([0.0, -0.75, 0.30])
    fwd = target - eye
    fwd /= np.linalg.norm(fwd)
    right = np.cross(fwd, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, fwd)
    return eye, np.stack([right, -up, fwd])  # rows: camera x (right), y (down), z (forward)


def _project(points: np.ndarray, cam: tuple[np.ndarray, np.ndarray]) -> np.ndarray:
    eye, R = cam
    pc = (np.asarray(points, dtype=float) - eye) @ R.T
    z = np.maximum(pc[..., 2], 1e-3)
    return np.stack([W / 2 + F * pc[..., 0] / z, H / 2 + F * pc[..., 1] / z, z], axis=-1)


def render_frame(batch, b: int) -> np.ndarray:
    """One (H, W, 3) uint8 frame of env ``b`` of a `HuntBatch`."""
    cfg, s = batch.config, batch.S[b]
    q = s["q"]
    frames = frame_transforms(CREATURE_DH, q, {"a4": cfg.creature.a4})
    body, head, jaw, tip = (frames[i, :3, 3] for i in (2, 3, 5, 7))
    cam = _camera(np.array([body[0], body[1], -0.05]))
    img = Image.new("RGB", (W, H), SKY)
    d = ImageDraw.Draw(img, "RGBA")
    horizon = _project(np.array([body[0], body[1] + 50.0, 0.0]), cam)[1]
    d.rectangle([0, horizon, W, H], fill=WATER)
    a = cfg.world.arena_half_width + cfg.world.body_margin
    corners = np.array([[-a, -a, 0], [a, -a, 0], [a, a, 0], [-a, a, 0]], dtype=float)
    d.polygon([tuple(p[:2]) for p in _project(corners, cam)], fill=SURFACE, outline=(235, 245, 255, 200))
    pb = _project(body, cam)
    r = F * 0.04 / pb[2]
    d.ellipse([pb[0] - r, pb[1] - r, pb[0] + r, pb[1] + r], fill=(70, 140, 70), outline=(30, 70, 30))
    if cfg.world.current:  # the water's velocity at the body, as the distance it carries water in 0.5 s
        u = current_at(s["current"], s["t"] * cfg.control_dt)[0]
        a0, a1 = _project(np.stack([body, body + 0.5 * u]), cam)[:, :2]
        d.line([tuple(a0), tuple(a1)], fill=(120, 220, 255), width=2)
        d.ellipse([a1[0] - 3, a1[1] - 3, a1[0] + 3, a1[1] + 3], fill=(120, 220, 255))
        d.text((6, 20), f"current {np.linalg.norm(u):.2f} m/s", fill=(20, 30, 60))
    chain = _project(np.stack([body, head, jaw, tip]), cam)
    d.line([tuple(p[:2]) for p in chain], fill=(225, 90, 110), width=3)
    head = head_position(batch.model, q[None])
    eyes = eye_positions(head, cfg.eye)[0]
    for pe in _project(eyes, cam):
        d.ellipse([pe[0] - 3, pe[1] - 3, pe[0] + 3, pe[1] + 3], fill=(250, 250, 210), outline=(20, 20, 20))
    for k in np.flatnonzero(s["alive"]):
        p = _project(s["pos"][k], cam)
        rr = max(2.0, F * 0.006 / p[2])
        d.ellipse([p[0] - rr, p[1] - rr, p[0] + rr, p[1] + rr], fill=(25, 25, 25))
        d.line([p[0] - 2 * rr, p[1] - rr, p[0] + 2 * rr, p[1] - rr], fill=(90, 90, 90), width=1)
    for k in np.flatnonzero(s["debris"]):  # floating debris: a brown speck on the surface (an insect to the eyes)
        p = _project(s["pos"][k], cam)
        rr = max(2.0, F * 0.006 / p[2])
        d.ellipse([p[0] - rr, p[1] - 0.5 * rr, p[0] + rr, p[1] + 0.5 * rr], fill=(120, 80, 40))
    seen = (s["alive"] | s["debris"])[None].astype(bool)
    ins = InsectState(s["pos"][None], s["vel"][None], seen, np.array([s["spawned"]]))
    views = render_eyes(head, ins, cfg.world, cfg.eye)[0]
    S = views.shape[-1]
    scale = max(1, 96 // S)
    for e in range(2):
        inset = Image.fromarray(views[e]).resize((S * scale, S * scale), Image.NEAREST).convert("RGB")
        x0 = W - (2 - e) * (S * scale + 6)
        img.paste(inset, (x0, 6))
        d.rectangle([x0 - 1, 5, x0 + S * scale, 6 + S * scale], outline=(20, 20, 20))
    d.text((6, 6), f"t = {s['t'] * cfg.control_dt:5.2f} s  caught {s['captures']}/{s['spawned']}",
           fill=(20, 30, 60))
    return np.asarray(img)


class SceneViewer:
    """A pygame window for `render_mode="human"`."""

    def __init__(self, width: int, height: int, fps: int) -> None:
        try:
            import pygame
        except ImportError as exc:  # pragma: no cover - pygame is a dependency
            raise ImportError("render_mode='human' needs pygame (pip install pygame)") from exc
        self._pg = pygame
        pygame.init()
        pygame.display.init()
        self.screen = pygame.display.set_mode((width, height))
        pygame.display.set_caption("AmphibianHunt")
        self.clock = pygame.time.Clock()
        self.fps = fps

    def show(self, frame: np.ndarray) -> None:
        surf = self._pg.surfarray.make_surface(np.transpose(frame, (1, 0, 2)))
        self.screen.blit(surf, (0, 0))
        self._pg.event.pump()
        self._pg.display.flip()
        self.clock.tick(self.fps)

    def close(self) -> None:
        self._pg.display.quit()
        self._pg.quit()
