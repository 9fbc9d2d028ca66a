"""Error of assumption 7's constant refraction correction, worst over all azimuths.

Insects on the grid of `envs.world.optics.constant_correction_errors` (7 eye depths over the body depth
band, 5 heights over the insect height band, 41 horizontal distances 0..arena_half_width from the head),
but at every azimuth 0..355 deg in 5 deg steps around the head (0 = world +x, 90 = world +y, the stereo
baseline) instead of along world +x only. Each is projected noise-free through the exact refraction
(`project`) and triangulated with the constant correction (`triangulate(..., "constant")`).

Prints, per band of the apparent angle off the optical axis in the left eye's pixel (the library's
definition): the worst 3D error over all azimuths and the azimuth where it occurs, the median over all
azimuths, the worst over all azimuths when binned instead by the farther-off-axis of the two eyes, the
x-axis-only worst and median (the library's `constant_correction_errors`, as in the tests) and how many
points triangulated as invalid (disparity <= 0). Then, for each binning, the off-axis angle below which
every point's error is within the 1 cm capture radius.

Run: .venv/bin/python benchmarks/refraction_error.py  (--samples N: N horizontal distances instead of 41,
for the worst-over-azimuth columns)
"""

from __future__ import annotations

import argparse

import numpy as np

from envs.creature.params import CreatureParams
from envs.world.optics import constant_correction_errors, eye_positions, pixel_rays, project, triangulate
from envs.world.params import EyeParams, WorldParams

BINS_DEG = (0, 10, 20, 30, 40, 48.6)
AZIMUTHS_DEG = np.arange(0, 360, 5)


def errors(world: WorldParams, eye: EyeParams, samples: int = 41) -> dict[str, np.ndarray]:
    """Apparent off-axis angles (deg; left eye, farther eye), azimuth (deg), 3D error (m), valid."""
    body_lo, body_hi = world.body_depth
    depths = np.linspace(body_lo, body_hi, 7) + CreatureParams().a4 + eye.eye_height
    heights = np.linspace(*world.insect_height, 5)
    rho = np.linspace(0.0, world.arena_half_width, samples)
    D, H, R, A = (g.ravel() for g in np.meshgrid(depths, heights, rho, AZIMUTHS_DEG, indexing="ij"))
    head = np.stack([np.zeros_like(D), np.zeros_like(D), D - eye.eye_height], axis=-1)
    eyes = eye_positions(head, eye)
    phi = np.radians(A)
    pts = np.stack([R * np.cos(phi), R * np.sin(phi), H], axis=-1)[:, None, :]
    w = world.replace(refraction=True)
    uv, _, front = project(eyes, pts, np.ones((len(D), 1), bool), w, eye)
    est, valid = triangulate(uv, eyes, eye, "constant", w.n_water)
    d = pixel_rays(uv, eye)[:, 0]  # (N, 2 eyes, 3)
    angle = np.degrees(np.arccos(np.clip(d[..., 2], -1, 1)))
    err = np.linalg.norm(est[:, 0] - pts[:, 0], axis=-1)
    return {"angle": angle[:, 0], "angle_far": angle.max(axis=1), "azimuth": A, "error": err,
            "valid": valid[:, 0] & front[:, 0], "front": front[:, 0]}


def fmt(x: float) -> str:
    return f"{x * 1000:.3g} mm" if x < 1 else f"{x:.3g} m"


def within(angle: np.ndarray, err: np.ndarray, radius: float) -> float:
    """Smallest off-axis angle (deg) of a point whose error exceeds ``radius`` (all of them: the largest)."""
    over = angle[err > radius]
    return float(over.min()) if len(over) else float(angle.max())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=41, help="horizontal distances per azimuth")
    samples = parser.parse_args().samples
    world, eye = WorldParams(), EyeParams()
    e = errors(world, eye, samples)
    x_only = {r["angle_deg"][0]: r for r in constant_correction_errors(world, eye, BINS_DEG)}
    print(f"constant refraction correction: {len(AZIMUTHS_DEG)} azimuths x "
          f"{len(e['angle']) // len(AZIMUTHS_DEG)} depth/height/distance points, noise-free")
    print("| off axis | worst error | at azimuth | median | worst, farther eye's angle | x axis only: worst |"
          " x axis only: median | invalid |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for lo, hi in zip(BINS_DEG[:-1], BINS_DEG[1:], strict=True):
        band = (e["angle"] >= lo) & (e["angle"] < hi) & e["front"]
        sel = band & e["valid"]
        i = np.flatnonzero(sel)[np.argmax(e["error"][sel])]
        far = e["error"][(e["angle_far"] >= lo) & (e["angle_far"] < hi) & e["valid"]].max()
        x = x_only[lo]
        print(f"| {lo:g}-{hi:g}° | {fmt(e['error'][i])} | {e['azimuth'][i]:g}° | "
              f"{fmt(np.median(e['error'][sel]))} | {fmt(far)} | {fmt(x['max_error_m'])} | "
              f"{fmt(x['median_error_m'])} | {int((band & ~e['valid']).sum())} |")
    ok, r = e["valid"], world.capture_radius
    on_x = ok & (e["azimuth"] == 0)
    for name, angle, sel in (("left eye's angle, all azimuths", e["angle"], ok),
                             ("farther eye's angle, all azimuths", e["angle_far"], ok),
                             ("left eye's angle, x axis only", e["angle"], on_x)):
        print(f"every error within the {r * 100:g} cm capture radius below "
              f"{within(angle[sel], e['error'][sel], r):.1f}° off axis ({name})")


if __name__ == "__main__":
    main()
