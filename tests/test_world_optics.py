"""Eyes, refraction and triangulation."""

import math

import numpy as np
import pytest

from envs.world import (
    EyeParams,
    WorldParams,
    eye_positions,
    project,
    snell_window_half_angle,
    stereo_depth_sigma,
    trace_refraction,
    triangulate,
)
from envs.world.optics import constant_correction_errors, pixel_rays

EYE = EyeParams()
WORLD = WorldParams()


def random_scene(n: int, seed: int, world: WorldParams = WORLD, k: int = 4):
    rng = np.random.default_rng(seed)
    head = np.stack([rng.uniform(-0.2, 0.2, n), rng.uniform(-0.2, 0.2, n),
                     rng.uniform(*world.body_depth, n) + 0.10], axis=-1)
    a = world.arena_half_width
    pts = np.stack([rng.uniform(-a, a, (n, k)), rng.uniform(-a, a, (n, k)),
                    rng.uniform(*world.insect_height, (n, k))], axis=-1)
    return eye_positions(head, EYE), pts


def test_eyes_are_a_symmetric_pair_on_the_head():
    eyes = eye_positions(np.array([0.1, 0.2, -0.05]), EYE)
    np.testing.assert_allclose(eyes, [[0.1, 0.2 - 0.015, -0.05], [0.1, 0.2 + 0.015, -0.05]])


def test_projection_then_triangulation_recovers_points_without_noise_or_refraction():
    world = WORLD.replace(refraction=False)
    eyes, pts = random_scene(500, 0, world)
    uv, _, front = project(eyes, pts, np.ones(pts.shape[:2], bool), world, EYE)
    est, valid = triangulate(uv, eyes, EYE)
    assert valid.all() and front.all()
    assert np.abs(est - pts).max() < 1e-3  # the bound; it is in fact exact:
    assert np.abs(est - pts).max() < 1e-9


def test_exact_refraction_correction_recovers_points():
    eyes, pts = random_scene(500, 1)
    uv, _, _ = project(eyes, pts, np.ones(pts.shape[:2], bool), WORLD, EYE)
    est, valid = triangulate(uv, eyes, EYE, "exact", WORLD.n_water)
    assert valid.all()
    assert np.abs(est - pts).max() < 1e-9
    raw, _ = triangulate(uv, eyes, EYE)
    assert np.abs(raw - pts).max() > 0.01  # without the correction refraction misleads


def test_noisy_stereo_stays_within_the_predicted_error_bound():
    world = WORLD.replace(refraction=False)
    sigma = 0.5
    n = 4000
    head = np.tile([0.0, 0.0, -0.10], (n, 1))
    eyes = eye_positions(head, EYE)
    pts = np.tile([0.03, -0.02, 0.06], (n, 1, 1))
    uv, _, _ = project(eyes, pts, np.ones((n, 1), bool), world, EYE)
    rng = np.random.default_rng(2)
    noisy = uv + rng.normal(0, sigma, uv.shape)
    est, valid = triangulate(noisy, eyes, EYE)
    depth = pts[0, 0, 2] - eyes[0, 0, 2]
    bound = stereo_depth_sigma(depth, EYE, sigma)
    err = est[:, 0, 2] - pts[:, 0, 2]
    assert valid.all()
    assert 0.8 < err.std() / bound < 1.25
    assert (np.abs(err) < 4 * bound).mean() > 0.995


def test_every_traced_ray_obeys_snell():
    rng = np.random.default_rng(3)
    n = 20000
    E = np.stack([rng.uniform(-1, 1, n), rng.uniform(-1, 1, n), -rng.uniform(1e-3, 0.5, n)], -1)
    P = np.stack([rng.uniform(-1, 1, n), rng.uniform(-1, 1, n), rng.uniform(1e-3, 0.5, n)], -1)
    P[:50, :2] = E[:50, :2] + rng.normal(0, 1e-9, (50, 2))  # nearly straight up
    P[50:100, 2] = 1e-4  # grazing
    S, sin_w, sin_a = trace_refraction(E, P, 1.333)
    np.testing.assert_allclose(sin_a, 1.333 * sin_w, rtol=0, atol=1e-9)
    np.testing.assert_array_equal(S[:, 2], 0.0)
    # S lies between E and P horizontally, on their vertical plane
    t = np.einsum("ij,ij->i", (S - E)[:, :2], (P - E)[:, :2]) / np.maximum(
        np.einsum("ij,ij->i", (P - E)[:, :2], (P - E)[:, :2]), 1e-300)
    assert (t >= -1e-12).all() and (t <= 1 + 1e-12).all()
    # Snell's window: every ray from the air arrives within asin(1/n) of the vertical
    assert sin_w.max() <= 1 / 1.333 + 1e-12


def test_a_point_straight_above_an_eye_shows_no_lateral_shift():
    eyes = eye_positions(np.array([[0.2, -0.1, -0.15]]), EYE)
    pts = eyes[:, :1, :].copy()
    pts[..., 2] = 0.07  # straight above the left eye
    uv, _, _ = project(eyes, pts, np.ones((1, 1), bool), WORLD, EYE)
    c = 0.5 * EYE.resolution
    assert uv[0, 0, 0] == pytest.approx(c, abs=1e-12) and uv[0, 0, 1] == pytest.approx(c, abs=1e-12)


def test_insects_appear_higher_above_the_horizon_than_they_are():
    eyes, pts = random_scene(300, 4)
    uv, _, _ = project(eyes, pts, np.ones(pts.shape[:2], bool), WORLD, EYE)
    d = pixel_rays(uv, EYE)[..., 0, :]  # left eye, apparent
    apparent = np.arcsin(np.clip(d[..., 2], -1, 1))
    true_dir = pts - eyes[:, None, 0, :]
    true = np.arctan2(true_dir[..., 2], np.linalg.norm(true_dir[..., :2], axis=-1))
    off_axis = np.linalg.norm(true_dir[..., :2], axis=-1) > 1e-6
    assert (apparent[off_axis] > true[off_axis]).all()
    assert (apparent >= math.pi / 2 - snell_window_half_angle(1.333) - 1e-9).all()


def test_constant_correction_error_over_the_depth_band(capsys):
    rows = constant_correction_errors(WORLD, EYE)
    with capsys.disabled():
        print("\nconstant refraction correction, worst error over the depth band:")
        for r in rows:
            lo, hi = r["angle_deg"]
            print(f"  {lo:4.1f}-{hi:4.1f} deg off axis: max {r['max_error_m'] * 1000:7.2f} mm, "
                  f"median {r['median_error_m'] * 1000:6.2f} mm ({r['n']} rays)")
    by_bin = {r["angle_deg"][0]: r for r in rows}
    assert by_bin[0]["max_error_m"] < 0.002  # the servo strikes with the target near the image centre
    assert by_bin[10]["max_error_m"] < 0.008
    assert by_bin[40]["max_error_m"] > 0.05  # near Snell's window edge the constant model breaks down
