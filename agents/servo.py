"""`VisualServoAgent`: the classical hunter the seed report plans, batched over envs, SB3-style `predict`.

It sees only the env's ``features`` observation (never the true insect state) and knows its own body
(`envs.creature.CreatureModel`: D, C, g, buoyancy) and its eyes' calibration. Each frame:

1. perception: decode the stereo pixels, triangulate each visible insect with the constant refraction
   correction (assumption 7), track them with constant-velocity Kalman filters (`agents.tracking`; or, with
   ``tracker="imm"``, interacting-multiple-model filters, a quiet and a maneuvering motion model), and
   pick the nearest one (assumption 9) with hysteresis, or (``target_order="earliest_exit"``) the one whose
   constant-velocity estimate leaves the arena first among those it can still reach (the oracle's planner,
   `agents.planner.plan_targets`, on the tracks instead of the true state), or (``"value"``) the first of
   the order that catches the most expected value (the planner's best order, each track's value guessed
   from its speed: `prey_value_estimate`);
2. control: image-based visual servoing drives the target's image point (mean of both eyes) to the image
   centre, v = lambda Z e + (the target's estimated velocity), commanding the body; the body rises to the top
   of its depth band; jaw and tongue point straight up; when the predicted lateral miss at the tip's arrival
   is within tolerance and the insect is within reach, the tongue shoots out at full force, then retracts,
   and the hunter re-targets;
3. torques: computed torque tau = D(q)(qdd_d) + C(q, qd) qd + g(q) - buoyancy, qdd_d from PD / velocity
   loops, clipped to the actuator limits and returned as the env's normalized torque action.

Steps 2 and 3 are `ServoController`: it takes, per env, a target (its position, velocity and its image
point when seen) from whatever front end chooses it; `VisualServoAgent` feeds it step 1, the privileged
`agents.oracle.OracleAgent` the true state. docs/servo.md has the equations and what each gain does.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from envs.creature import CreatureModel
from envs.hunt import layout
from envs.hunt.config import HuntConfig
from envs.hunt.introspect import episode_limit, hunt_config
from envs.hunt.layout import N_DOF
from envs.world import eye_positions, head_position, triangulate
from envs.world.optics import stereo_depth, stereo_point_sigma

from .planner import PLAN_OVERHEAD, PLAN_SPEED, make_plan, plan_targets
from .tracking import IMMTracker, InsectTracker

CONFIG = Path(__file__).resolve().parents[1] / "configs" / "servo.yaml"
APPROACH, STRIKE, RETRACT = 0, 1, 2


@dataclass(frozen=True)
class ServoGains:
    """The hunter's gains. Their values live in one place, `configs/servo.yaml` (docs/servo.md explains
    each): `from_yaml` reads it, and the agent does so when given no gains."""

    ibvs_gain: float
    max_body_speed: float
    body_velocity_gain: float
    heave_kp: float
    heave_kd: float
    joint_kp: float
    joint_kd: float
    depth_margin: float
    strike_tolerance: float
    strike_overshoot: float
    tongue_accel: float
    retarget_ratio: float
    track_gate: float
    track_accel_noise: float
    max_misses: int
    imm_accel_noise: float
    imm_maneuver_noise: float
    imm_stay: float
    sweep_spacing: float
    screen_height: float

    @classmethod
    def from_yaml(cls, path: str | Path = CONFIG) -> ServoGains:
        data = yaml.safe_load(Path(path).read_text()) or {}
        known = {f.name for f in fields(cls)}
        unknown, missing = set(data) - known, known - set(data)
        if unknown:
            raise ValueError(f"unknown servo gain(s) {sorted(unknown)} in {path}")
        if missing:
            raise ValueError(f"servo gain(s) {sorted(missing)} missing from {path}")
        return cls(**data)


class ServoController:
    """The servo's control stack for n envs: visual servoing on a target, interception and the strike's
    phases (APPROACH, STRIKE, RETRACT per env), computed torque. A front end (perception and target choice)
    subclasses it and calls `command` once per frame with each env's target."""

    def __init__(self, config: HuntConfig, n_envs: int = 1, gains: ServoGains | None = None) -> None:
        if config.action_mode != "torque":
            raise ValueError(f"{type(self).__name__} commands torques: action_mode must be 'torque', got "
                             f"{config.action_mode!r}")
        self.config, self.n_envs = config, n_envs
        self.gains = gains or ServoGains.from_yaml()
        self.model = CreatureModel(config.creature)
        e = config.eye
        self.f, self.c, self.res, self.b = e.focal_px(), 0.5 * e.resolution, e.resolution, e.baseline
        self.K = config.world.max_insects
        self.lo, self.hi = np.asarray(config.creature.q_lower), np.asarray(config.creature.q_upper)
        self.vlim = np.asarray(config.velocity_limit)
        self.tau_lim = np.asarray(config.tau_limit)
        self.dt = config.control_dt

    def _reset_control(self, n: int) -> None:
        self.mode = np.zeros(n, dtype=int)
        self.strike_len = np.zeros(n)

    def _restart_control(self, start: np.ndarray) -> None:
        """New episodes in the envs ``start``: the tongue's phase back to APPROACH."""
        self.mode[start] = APPROACH

    def command(self, q: np.ndarray, qd: np.ndarray, head: np.ndarray, has: np.ndarray, p_t: np.ndarray,
                v_t: np.ndarray, uv: np.ndarray, seen: np.ndarray, search: np.ndarray | None = None) -> np.ndarray:
        """Actions (B, N_DOF) for the env's normalized torque action, and the strike phases advanced.

        q, qd (B, N_DOF): the pose; head (B, 3) m; has (B,): whether the env has a target; p_t, v_t (B, 3):
        its position (m) and velocity (m/s); uv (B, 4): its stereo pixels, used where ``seen`` (B,); search
        (B, 2) m/s: the body's horizontal velocity where it has no target (None: it holds still)."""
        g, B = self.gains, self.n_envs
        # image-based visual servoing on the target's image point e = (x_c, y_c), the mean of both eyes'
        # normalized pixels, with the stereo depth Z: the eyes only translate, so the point-feature
        # interaction matrix is -I/Z and v_c = lambda Z e. Between measurements, the target estimate's
        # paraxial projection stands in.
        rel = p_t - head
        Z = np.maximum(rel[:, 2] * self.config.world.n_water, 1e-3)
        e_x = rel[:, 1] / Z  # camera x = world y
        e_y = -rel[:, 0] / Z  # camera y = world -x
        seen = seen & (uv[:, 0] - uv[:, 2] > 1e-6)
        Z = np.where(seen, stereo_depth(uv, self.config.eye, min_disparity=1e-6), Z)
        e_x = np.where(seen, (0.5 * (uv[:, 0] + uv[:, 2]) - self.c) / self.f, e_x)
        e_y = np.where(seen, (0.5 * (uv[:, 1] + uv[:, 3]) - self.c) / self.f, e_y)
        vc_x, vc_y = g.ibvs_gain * Z * e_x, g.ibvs_gain * Z * e_y
        v_world = np.stack([-vc_y, vc_x], axis=-1) + v_t[:, :2]  # + feed-forward of the target's motion
        speed = np.linalg.norm(v_world, axis=-1, keepdims=True)
        v_world *= np.minimum(1.0, g.max_body_speed / np.maximum(speed, 1e-9))
        v_world = np.where(has[:, None], v_world, 0.0 if search is None else search)
        qdd = np.zeros((B, N_DOF))
        qdd[:, 1] = g.body_velocity_gain * (-v_world[:, 0] - qd[:, 1])  # body x = -q2
        qdd[:, 2] = g.body_velocity_gain * (v_world[:, 1] - qd[:, 2])
        top = self.hi[0] - g.depth_margin
        qdd[:, 0] = g.heave_kp * (top - q[:, 0]) - g.heave_kd * qd[:, 0]
        jaw_goal = np.array([np.pi / 2, 0.0, 0.0])
        qdd[:, 3:6] = g.joint_kp * (jaw_goal - q[:, 3:6]) - g.joint_kd * qd[:, 3:6]
        # the strike: time to reach the insect, where it will be then, and whether that is a hit
        height = p_t[:, 2] - head[:, 2]
        t_hit = np.sqrt(2.0 * np.maximum(height, 0.0) / g.tongue_accel) + self.dt
        miss = np.linalg.norm(p_t[:, :2] + v_t[:, :2] * t_hit[:, None] - head[:, :2], axis=-1)
        reach = self.hi[6] - 0.002
        go = has & (self.mode == APPROACH) & (miss < g.strike_tolerance) & (height > 0) & (height < reach)
        go &= q[:, 6] < 0.005
        self.strike_len = np.where(go, np.minimum(height + g.strike_overshoot, reach), self.strike_len)
        self.mode = np.where(go, STRIKE, self.mode)
        done_out = (self.mode == STRIKE) & (q[:, 6] >= self.strike_len - 0.003)
        self.mode = np.where(done_out, RETRACT, self.mode)
        done_in = (self.mode == RETRACT) & (q[:, 6] < 0.003)
        self.mode = np.where(done_in, APPROACH, self.mode)
        qdd[:, 6] = g.joint_kp * (0.0 - q[:, 6]) - g.joint_kd * qd[:, 6]
        # computed torque, net of buoyancy (the creature knows its weight in water)
        tau = self.model.inverse_dynamics(q, qd, qdd) - self.model.water_force(q, np.zeros_like(qd))
        tau[:, 6] = np.where(self.mode == STRIKE, self.tau_lim[6], tau[:, 6])  # full force out
        return np.clip(tau / self.tau_lim, -1.0, 1.0).astype(np.float32)


# the servo's target choices, from its tracks: nearest-first (default, assumption 9), earliest exit first, or
# the order that catches the most expected value (`prey_value_estimate`: the forage tier's prey kinds)
TARGET_ORDERS = ("nearest", "earliest_exit", "value")
TRACKERS = ("kalman", "imm")  # its trackers: constant-velocity Kalman (default), interacting multiple models
# what it does with its eyes' latency (EyeParams.latency, which it knows as part of its own body): take the
# picture as the present (the report's servo, default), or triangulate from where the head was when the
# picture was taken and predict the tracks forward over the delay (a Smith predictor on the tracks)
DELAYS = ("ignore", "predict")
# what it does while it sees nothing to hunt: hold still (the report's servo, default: its eyes see the whole
# arena), or sweep the arena in lanes its eyes' sight range apart (EyeParams.sight_range, which it knows as
# part of its own eyes) until a track is confirmed
SEARCHES = ("hold", "sweep")
# how it triangulates its stereo pixels: the report's constant refraction correction (assumption 7: straight
# rays, the height above the surface divided by n; default), or refracting both pixel rays at the flat surface,
# whose height it knows from its own depth (`envs.world.triangulate(..., "exact")`: the surface-aware stereo)
TRIANGULATIONS = ("constant", "exact")
# which tracks it may hunt: every confirmed one (the report's servo, default: whatever the eyes see is an
# insect), or (screen "height") only those whose estimated height is at least `ServoGains.screen_height` above
# the water, since an insect flies and a speck of floating debris (`envs.world.debris`) lies on the surface
SCREENS = ("all", "height")
WAYPOINT_REACHED = 0.03  # m: a sweep waypoint counts as reached this near the head
EXIT_MIN_HITS = 30  # frames a track must have been measured before its velocity ranks it (training seeds)


def prey_value_estimate(speed: np.ndarray, config: HuntConfig) -> np.ndarray:
    """The expected value of insects flying at horizontal ``speed`` (m/s, any shape), from the world's prey
    kinds, which the hunter knows as the task's (`envs.world.prey`): a small insect's speed is uniform in
    ``speed``, a large one's (chance ``large_fraction``, worth ``large_value``) that times ``large_speed``;
    the posterior chance of large given the speed, by Bayes, weights the values. Faster than any small
    insect: large; slower than any large one: small. All ones without prey kinds."""
    w = config.world
    speed = np.asarray(speed, dtype=float)
    if not w.prey_kinds:
        return np.ones_like(speed)
    lo, hi = w.speed
    f, p = w.large_speed, w.large_fraction
    width = max(hi - lo, 1e-9)
    like_small = np.where((speed >= lo) & (speed <= hi), 1.0 / width, 0.0)
    like_large = np.where((speed >= f * lo) & (speed <= f * hi), 1.0 / (f * width), 0.0)
    num, den = p * like_large, p * like_large + (1.0 - p) * like_small
    large = np.where(den > 0, num / np.maximum(den, 1e-300), (speed > 0.5 * (hi + f * lo)).astype(float))
    return 1.0 + (w.large_value - 1.0) * large


def sweep_waypoints(config: HuntConfig, spacing: float = 1.0) -> np.ndarray:
    """The search sweep's path (n, 2) m: lanes along y across the insects' arena, at most ``spacing`` sight
    ranges apart (`ServoGains.sweep_spacing`; at 1 every point of the arena is within half a sight range of a
    lane), their ends in boustrophedon order. Unlimited sight (`EyeParams.sight_range` 0), or one lane as wide
    as the arena: both ends at the arena's centre, where the search waits."""
    if not (isinstance(spacing, int | float) and math.isfinite(spacing) and spacing > 0):
        raise ValueError(f"sweep_spacing must be a number > 0 (sight ranges between lanes), got {spacing!r}")
    w = config.world
    half = w.arena_half_width
    sight = config.eye.sight_range(w.insect_radius)
    spacing = spacing * sight if sight > 0 else 2.0 * half
    lanes = max(1, math.ceil(2.0 * half / spacing))
    xs = -half + (np.arange(lanes) + 0.5) * (2.0 * half / lanes)
    end = max(half - 0.5 * spacing, 0.0)
    points = []
    for i, x in enumerate(xs):
        ys = (-end, end) if i % 2 == 0 else (end, -end)
        points += [(x, ys[0]), (x, ys[1])]
    return np.asarray(points, dtype=float)


class VisualServoAgent(ServoController):
    def __init__(self, config: HuntConfig, n_envs: int = 1, gains: ServoGains | None = None,
                 target_order: str = "nearest", max_episode_steps: int | None = None,
                 tracker: str = "kalman", delay: str = "ignore", search: str = "hold",
                 triangulation: str = "constant", screen: str = "all") -> None:
        if config.obs_mode != "features":
            raise ValueError(f"VisualServoAgent needs obs_mode='features', got {config.obs_mode!r}")
        for name, value, choices in (("target_order", target_order, TARGET_ORDERS), ("tracker", tracker, TRACKERS),
                                     ("delay", delay, DELAYS), ("search", search, SEARCHES),
                                     ("triangulation", triangulation, TRIANGULATIONS), ("screen", screen, SCREENS)):
            if value not in choices:
                raise ValueError(f"{name} must be one of {choices}, got {value!r}")
        self.triangulation = triangulation
        self.screen = screen
        self.search = search
        self.tracker_name = tracker
        self.delay = delay
        self.lag = config.lag_frames if delay == "predict" else 0  # frames its picture is late
        super().__init__(config, n_envs, gains)
        self.waypoints = sweep_waypoints(config, self.gains.sweep_spacing) if search == "sweep" else np.zeros((0, 2))
        e = config.eye
        self.sigma_px = max(e.pixel_noise, 0.29 if e.quantize else 0.05)
        self.target_order, self.max_episode_steps = target_order, max_episode_steps
        self._reset_memory(n_envs)

    @classmethod
    def from_env(cls, env: Any, gains: ServoGains | None = None, target_order: str = "nearest",
                 tracker: str = "kalman", delay: str = "ignore", search: str = "hold",
                 triangulation: str = "constant", screen: str = "all") -> VisualServoAgent:
        config, n = hunt_config(env)
        steps = None
        if target_order != "nearest":  # the episode's length (a task parameter, not the insects' state)
            try:
                steps = episode_limit(env)
            except ValueError:
                steps = None
        return cls(config, n, gains, target_order, steps, tracker, delay, search, triangulation, screen)

    def _reset_memory(self, n: int) -> None:
        g = self.gains
        self.n_envs = n
        if self.tracker_name == "imm":
            self.tracker = IMMTracker(n, self.K, self.dt, (g.imm_accel_noise, g.imm_maneuver_noise), g.track_gate,
                                      g.max_misses, g.imm_stay)
        else:
            self.tracker = InsectTracker(n, self.K, self.dt, g.track_accel_noise, g.track_gate, g.max_misses)
        self.target = np.full(n, -1)
        self.frames = np.zeros(n, dtype=np.int64)  # frames seen in each env's episode
        self.heads = np.zeros((self.lag + 1, n, 3))  # delay "predict": the head's last lag + 1 positions
        self.waypoint = np.full(n, -1)  # search "sweep": the waypoint each env swims to (-1: choose the nearest)
        self.sweep_dir = np.ones(n, dtype=np.int64)  # and which way along the lanes (+1, -1: back and forth)
        self._reset_control(n)

    # ------------------------------------------------------------------ perception
    def decode(self, obs: np.ndarray) -> dict[str, np.ndarray]:
        """The env's features rows (`envs.hunt.layout`): uv (B, K, 4) px, visible (B, K), q, qd (B, N_DOF)."""
        return layout.decode_features(obs, self.K, self.res, self.lo, self.hi, self.vlim)

    def _perceive(self, d: dict[str, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
        head = head_position(self.model, d["q"])
        eyes = eye_positions(self._seen_head(head), self.config.eye)
        eye, n_water = self.config.eye, self.config.world.n_water
        pts, ok = triangulate(d["uv"], eyes, eye, self.triangulation, n_water)
        ok &= d["visible"]
        Z = np.maximum(stereo_depth(d["uv"], eye, min_disparity=1e-6), 1e-3)
        sigma = stereo_point_sigma(Z, eye, self.sigma_px, n_water) + 1e-4
        self.tracker.predict()
        self.tracker.update(pts, ok, sigma)
        return head, eyes

    def _seen_head(self, head: np.ndarray) -> np.ndarray:
        """Where the head was when the picture now arriving was taken: now, or (delay "predict") lag frames
        back (the episode's first frame until then, as the env shows it)."""
        if self.lag == 0:
            return head
        self._age = np.minimum(self.frames, self.lag) * self.dt  # the picture's age, s
        n = self.lag + 1
        idx = np.arange(self.n_envs)
        fresh = self.frames == 0
        self.heads[:, fresh] = head[fresh]  # a new episode: every slot is its first frame
        self.heads[self.frames % n, idx] = head
        return self.heads[np.maximum(self.frames - self.lag, 0) % n, idx]

    def estimate(self) -> np.ndarray:
        """The tracks' state (B, M, 6) now: the tracker's, or (delay "predict") advanced at constant velocity
        over the picture's age."""
        x = self.tracker.x
        if self.lag == 0:
            return x
        out = x.copy()
        out[..., :3] += x[..., 3:] * self._age[:, None, None]
        return out

    def _huntable(self, x: np.ndarray) -> np.ndarray:
        """(B, M): the tracks it may choose (x: their estimates): live ones, or (screen "height") those flying
        above the water. A target is kept mid-strike while its track lives, whatever its height."""
        active = self.tracker.active
        if self.screen == "height":
            active = active & (x[..., 2] >= self.gains.screen_height)
        return active

    def _choose_targets(self, head: np.ndarray) -> None:
        if self.target_order != "nearest":
            self._choose_planned(head)
            return
        tr = self.tracker
        x = self.estimate()
        idx = np.arange(self.n_envs)
        dist = np.linalg.norm(x[..., :3] - head[:, None, :], axis=-1)
        huntable = self._huntable(x)
        dist = np.where(huntable & (tr.hits >= 2), dist, np.inf)
        best = dist.argmin(axis=1)
        has_best = np.isfinite(dist[idx, best])
        cur = self.target
        approach = self.mode == APPROACH
        cur_live = (cur >= 0) & tr.active[idx, np.maximum(cur, 0)]
        cur_ok = cur_live & huntable[idx, np.maximum(cur, 0)]
        cur_d = np.where(cur_ok, dist[idx, np.maximum(cur, 0)], np.inf)
        switch = has_best & (~cur_ok | (dist[idx, best] < self.gains.retarget_ratio * cur_d))
        switch &= approach  # never change target mid-strike
        keep = np.where(approach, cur_ok, cur_live)
        self.target = np.where(switch, best, np.where(keep, cur, -1))

    def _choose_planned(self, head: np.ndarray) -> None:
        """The oracle's planner (`agents.planner.plan_targets`) on the confirmed tracks' constant-velocity
        estimates instead of the true state: order "earliest_exit" (earliest exit first), or for "value" its
        order "best" (the most value caught) with each track's value estimated from its speed
        (`prey_value_estimate`); replanned only while approaching (never mid-strike), a target kept while its
        track lives otherwise."""
        tr = self.tracker
        x = np.ascontiguousarray(self.estimate())
        active = self._huntable(x)
        alive = active & (tr.hits >= EXIT_MIN_HITS)
        alive |= active & (tr.hits >= 2) & ~alive.any(axis=1, keepdims=True)  # none converged yet: any confirmed
        horizon = np.inf if self.max_episode_steps is None else float(self.max_episode_steps)
        remaining = np.maximum(horizon - self.frames, 0.0) * self.dt
        w = self.config.world
        cur = np.asarray(self.target, dtype=np.int64)
        out = np.empty(self.n_envs, dtype=np.int64)
        if self.target_order == "value":
            order = "best"
            value = prey_value_estimate(np.hypot(x[..., 3], x[..., 4]), self.config)
        else:
            order = "earliest_exit"
            value = np.ones(alive.shape)
        plan = make_plan(order, PLAN_SPEED, PLAN_OVERHEAD, 0.0, w.arena_half_width, w.boundary == "leave", self.dt)
        plan_targets(np.ascontiguousarray(x[..., :3]), np.ascontiguousarray(x[..., 3:]), alive,
                     np.ascontiguousarray(value), np.ascontiguousarray(head, dtype=np.float64),
                     remaining.astype(np.float64), cur, self.mode == APPROACH, plan, out)
        idx = np.arange(self.n_envs)
        cur_ok = (cur >= 0) & tr.active[idx, np.maximum(cur, 0)]
        self.target = np.where(self.mode == APPROACH, out, np.where(cur_ok, cur, -1))

    # ------------------------------------------------------------------ control
    def predict(self, obs: np.ndarray, state: Any = None, episode_start: np.ndarray | None = None,
                deterministic: bool = True) -> tuple[np.ndarray, Any]:
        """Actions (B, N_DOF) (or (N_DOF,) for one observation) for the env's normalized torque action."""
        obs = np.asarray(obs, dtype=np.float64)
        single = obs.ndim == 1
        obs = obs[None] if single else obs
        size = layout.obs_size("features", self.K)
        if obs.shape[1] != size:
            raise ValueError(f"obs must have {size} features, got {obs.shape[1]}")
        if obs.shape[0] != self.n_envs:
            self._reset_memory(obs.shape[0])
        if episode_start is not None:
            start = np.asarray(episode_start, dtype=bool).reshape(-1)
            if start.any():
                self.tracker.reset(start)
                self.target[start] = -1
                self.frames[start] = 0
                self.waypoint[start] = -1
                self.sweep_dir[start] = 1
                self._restart_control(start)
        d = self.decode(obs)
        head, _ = self._perceive(d)
        self._choose_targets(head)
        self.frames += 1
        action = self._control(d, head)
        return (action[0] if single else action), state

    def _control(self, d: dict[str, np.ndarray], head: np.ndarray) -> np.ndarray:
        """The tracked target's estimate and, where this frame measured it, its stereo pixels -> `command`."""
        idx = np.arange(self.n_envs)
        has = self.target >= 0
        tx = self.estimate()[idx, np.maximum(self.target, 0)]  # (B, 6) target estimate
        k = self.tracker.matched[idx, np.maximum(self.target, 0)]
        seen = has & (k >= 0) & (self.lag == 0)  # a late picture's pixels are not where the target is now
        uv = d["uv"][idx, np.maximum(k, 0)]
        search = self._sweep(head, has) if self.search == "sweep" else None
        return self.command(d["q"], d["qd"], head, has, tx[:, :3], tx[:, 3:], uv, seen, search)

    def _sweep(self, head: np.ndarray, has: np.ndarray) -> np.ndarray:
        """Search "sweep": the body's velocity (B, 2) m/s, at the servo's top speed towards its waypoint, for
        the envs without a target. Each search starts at the waypoint nearest the head (a new episode, or a
        target caught or lost); a reached waypoint passes it on to the next along the lanes, back and forth."""
        W = self.waypoints
        idx = np.arange(self.n_envs)
        self.waypoint = np.where(has, -1, self.waypoint)
        gap = W[None, :, :] - head[:, None, :2]  # (B, n, 2)
        self.waypoint = np.where(self.waypoint < 0, np.linalg.norm(gap, axis=-1).argmin(axis=1), self.waypoint)
        reached = ~has & (np.linalg.norm(gap[idx, self.waypoint], axis=-1) < WAYPOINT_REACHED)
        nxt = self.waypoint + self.sweep_dir
        turn = reached & ((nxt < 0) | (nxt >= len(W)))
        self.sweep_dir = np.where(turn, -self.sweep_dir, self.sweep_dir)
        self.waypoint = np.where(reached, self.waypoint + self.sweep_dir, self.waypoint)
        to = W[self.waypoint] - head[:, :2]
        return self.gains.max_body_speed * to / np.maximum(np.linalg.norm(to, axis=-1, keepdims=True), 1e-9)
