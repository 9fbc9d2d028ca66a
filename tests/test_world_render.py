import numpy as np

from envs.world import EyeParams, WorldParams, background, eye_positions, project, render_eyes, spawn
from envs.world.render import INSECT, SKY, WATER

EYE = EyeParams()


def one_insect(pos, head=(0.0, 0.0, -0.08)):
    world = WorldParams(n_insects=(1, 1), max_insects=1)
    s = spawn(np.random.default_rng(0), world, 1)
    s = s._replace(pos=np.array([[pos]], dtype=float))
    return world, s, np.array([head], dtype=float)


def test_blob_centroid_lies_on_the_projected_point():
    rng = np.random.default_rng(1)
    S = EYE.image_size
    for _ in range(40):
        pos = [rng.uniform(-0.08, 0.08), rng.uniform(-0.08, 0.08), rng.uniform(0.02, 0.1)]
        world, s, head = one_insect(pos)
        img = render_eyes(head, s, world, EYE).astype(float)
        uv, _, _ = project(eye_positions(head, EYE), s.pos, s.alive, world, EYE)
        uv = uv[0, 0] * S / EYE.resolution
        bg = background(world.n_water, world.refraction, EYE.fov_deg, S)
        for e in range(2):
            dark = np.clip(bg - img[0, e], 0, None)
            u, v = uv[2 * e], uv[2 * e + 1]
            jj, ii = np.meshgrid(np.arange(S) + 0.5, np.arange(S) + 0.5)
            win = (np.abs(jj - u) < 6) & (np.abs(ii - v) < 6)
            w = dark * win
            cu, cv = (w * jj).sum() / w.sum(), (w * ii).sum() / w.sum()
            assert abs(cu - u) < 0.5 and abs(cv - v) < 0.5, (cu, u, cv, v)


def test_background_is_sky_in_snells_window_and_water_outside():
    S = EYE.image_size
    bg = background(1.333, True, EYE.fov_deg, S)
    assert bg[S // 2, S // 2] == SKY and bg[0, 0] == WATER
    window_px = EYE.focal_px(S) * np.tan(np.arcsin(1 / 1.333))
    r = np.hypot(*np.meshgrid(np.arange(S) + 0.5 - S / 2, np.arange(S) + 0.5 - S / 2))
    assert (bg[r < window_px - 1] == SKY).all() and (bg[r > window_px + 1] == WATER).all()
    assert (background(1.333, False, EYE.fov_deg, S) == SKY).all()


def test_blob_size_follows_distance_and_batches_render_independently():
    near_w, near, head = one_insect([0.0, 0.0, 0.02], head=(0.0, 0.0, -0.03))
    far_w, far, _ = one_insect([0.0, 0.0, 0.10], head=(0.0, 0.0, -0.03))
    a = render_eyes(head, near, near_w, EYE)
    b = render_eyes(head, far, far_w, EYE)
    darkened = lambda img: (img < SKY - 20).sum()  # noqa: E731
    assert darkened(a) > darkened(b) > 0
    assert a.min() < INSECT + 60
    world = WorldParams(n_insects=(1, 4), max_insects=4)
    s = spawn(np.random.default_rng(3), world, 6)
    heads = np.tile([0.0, 0.0, -0.05], (6, 1))
    imgs = render_eyes(heads, s, world, EYE)
    assert imgs.shape == (6, 2, 64, 64) and imgs.dtype == np.uint8
    for b_ in range(6):
        single = s._replace(pos=s.pos[b_:b_ + 1], vel=s.vel[b_:b_ + 1], alive=s.alive[b_:b_ + 1],
                            n_spawned=s.n_spawned[b_:b_ + 1])
        np.testing.assert_array_equal(render_eyes(heads[b_:b_ + 1], single, world, EYE)[0], imgs[b_])
    dead = s._replace(alive=np.zeros_like(s.alive))
    blank = render_eyes(heads, dead, world, EYE)
    assert (blank == np.round(background(world.n_water, True, EYE.fov_deg, 64))).all()
