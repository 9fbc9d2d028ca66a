"""`OracleAgent`: the privileged hunter, the servo's controller fed the true state and a planned target order.

A ceiling reference, not a hunter the benchmark's agents could be: it reads the env's true state record
(the insects' positions and velocities, q and qd exactly; `true_states`) instead of the eyes, and sees its
target's image point through the exact refraction (`envs.world.project`, noise-free). Its target order is
planned each frame over the insects' true future paths (straight flight; a `leave` arena's exit time is
known): the body is modelled swimming at ``plan_speed`` and each catch costing ``plan_overhead`` s, an insect
counts as catchable if the model reaches it before it leaves (or the episode ends), and the order catches
the most value (the insects' values from the true state: each worth 1, but the forage tier's large prey),
then leaves the most time to spare at its tightest catch (before that insect leaves, or
the episode ends), then catches soonest (the sum of catch times). ``order="best"`` searches every order (up to
`MAX_EXACT_ORDER` live insects; earliest-exit-first beyond), ``"earliest_exit"`` targets the catchable
insect that leaves first, ``"nearest"`` the nearest insect (the servo's rule, without its hysteresis). The
chosen target then drives `agents.servo.ServoController`, the servo's own visual servoing, interception,
strike and computed torque, with the oracle's own gains (configs/oracle.yaml: configs/servo.yaml's with a faster
swim cap, approach and tongue PD) and the strike aimed with the tongue's tip (`OracleAgent._aim`: the servoing
puts the tilted tip, not the head, under the insect, and the strike waits for the tip's predicted miss).
docs/servo.md, "The oracle".
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from envs.hunt.config import HuntConfig
from envs.hunt.introspect import episode_limit, hunt_batch, true_states
from envs.world import eye_positions, head_position, project

from .planner import KEEP_TOLERANCE, ORDERS, make_plan, plan_targets
from .servo import APPROACH, ServoController, ServoGains

__all__ = ["ORDERS", "OracleAgent", "episode_limit", "hunt_batch", "oracle_config", "oracle_gains", "plan_targets",
           "true_states"]

CONFIG = Path(__file__).resolve().parents[1] / "configs" / "oracle.yaml"
ORACLE_KEYS = ("gains", "plan_speed", "plan_overhead", "strike_tilt", "tilt_max", "head_lead")


def oracle_config(path: str | Path = CONFIG) -> dict[str, Any]:
    """configs/oracle.yaml: ``gains`` (the `ServoGains` fields the oracle sets apart from configs/servo.yaml),
    ``plan_speed``, ``plan_overhead`` (its planner's body model), ``strike_tilt``, ``tilt_max`` and
    ``head_lead`` (the tip-aimed strike: `OracleAgent._aim`)."""
    data = yaml.safe_load(Path(path).read_text()) or {}
    unknown, missing = set(data) - set(ORACLE_KEYS), set(ORACLE_KEYS) - set(data)
    if unknown or missing:
        raise ValueError(f"{path}: unknown key(s) {sorted(unknown)}, missing {sorted(missing)}")
    known = {f.name for f in dataclasses.fields(ServoGains)}
    if set(data["gains"] or {}) - known:
        raise ValueError(f"unknown servo gain(s) {sorted(set(data['gains']) - known)} in {path}")
    return data


def oracle_gains(path: str | Path = CONFIG) -> ServoGains:
    """The oracle's gains: configs/servo.yaml's, with configs/oracle.yaml's ``gains`` in their place."""
    return dataclasses.replace(ServoGains.from_yaml(), **(oracle_config(path)["gains"] or {}))


# -------------------------------------------------------------------------------------------------- agent
class OracleAgent(ServoController):
    """The servo's controller on the true state with a planned target order (module doc)."""

    def __init__(self, config: HuntConfig, states: np.ndarray, max_episode_steps: int | None = None,
                 gains: ServoGains | None = None, order: str = "best", plan_speed: float | None = None,
                 plan_overhead: float | None = None, strike_tilt: bool | None = None,
                 tilt_max: float | None = None, head_lead: float | None = None) -> None:
        if order not in ORDERS:
            raise ValueError(f"order must be one of {ORDERS}, got {order!r}")
        own = oracle_config()
        plan_speed = own["plan_speed"] if plan_speed is None else plan_speed
        plan_overhead = own["plan_overhead"] if plan_overhead is None else plan_overhead
        if not (plan_speed > 0 and plan_overhead >= 0):
            raise ValueError(f"plan_speed must be > 0 and plan_overhead >= 0, got {plan_speed!r}, {plan_overhead!r}")
        super().__init__(config, len(states), gains or oracle_gains())
        self.states = states
        self.max_episode_steps = max_episode_steps
        self.order, self.plan_speed, self.plan_overhead = order, float(plan_speed), float(plan_overhead)
        self.strike_tilt = bool(own["strike_tilt"] if strike_tilt is None else strike_tilt)
        self.tilt_max = float(own["tilt_max"] if tilt_max is None else tilt_max)
        self.head_lead = float(own["head_lead"] if head_lead is None else head_lead)
        w = config.world
        self._world = (w.arena_half_width, w.boundary == "leave")
        self._sight = config.eye.replace(detect_px=0.0)  # privileged: it sees past dim light, leaves and canopy
        self.target = np.full(self.n_envs, -1, dtype=np.int64)
        self._reset_control(self.n_envs)

    @classmethod
    def from_env(cls, env: Any, gains: ServoGains | None = None, order: str = "best", **own: Any) -> OracleAgent:
        """An oracle reading ``env``'s true state: a HuntingEnv or HuntingVectorEnv, wrapped or not. ``own``:
        plan_speed, plan_overhead, strike_tilt, tilt_max, head_lead (configs/oracle.yaml's unless given)."""
        _, batch = hunt_batch(env)
        return cls(batch.config, batch.S, episode_limit(env), gains, order, **own)

    def _aim(self, q: np.ndarray, qd: np.ndarray, head: np.ndarray, p_t: np.ndarray,
             v_t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The point the controller servos on, and the strike tolerance its test gets, per env (``strike_tilt``).

        The tongue's tip sweeps along the chain's angle from vertical in the x-z plane, theta = q[3] - pi/2 +
        q[5] (the chain swings about world y), here extrapolated to the tip's arrival t_hit (the servo's
        interception timing): it passes the insect's height h at h tan(theta) along x from the head. The
        aim point is the insect shifted back by that (theta clipped to ``tilt_max``), so the servoing puts the
        tilted tip, not the head, under the insect; and the strike goes only when the tip's predicted miss
        is within `strike_tolerance`: the tolerance handed to the servo's own test is shifted, per env, by
        the difference between the tip's miss and the one the servo computes on the aim point."""
        g = self.gains
        if not self.strike_tilt:
            return p_t, g.strike_tolerance
        height = np.maximum(p_t[:, 2] - head[:, 2], 0.0)
        t_hit = np.sqrt(2.0 * height / g.tongue_accel) + self.dt
        tilt = np.clip(q[:, 3] - 0.5 * np.pi + q[:, 5] + (qd[:, 3] + qd[:, 5]) * t_hit, -1.2, 1.2)
        p_aim = p_t.copy()
        p_aim[:, 0] -= height * np.tan(np.clip(tilt, -self.tilt_max, self.tilt_max))
        lead = p_t[:, :2] + v_t[:, :2] * t_hit[:, None] - head[:, :2]
        lead_aim = lead + (p_aim - p_t)[:, :2]
        miss_aim = np.linalg.norm(lead_aim, axis=-1)  # what the servo's test computes on the aim point
        lead[:, 0] -= height * np.tan(tilt)
        # the head's own motion over t_hit (world x = -q[1], y = q[2]), a fraction as the servo slows it
        lead[:, 0] += self.head_lead * qd[:, 1] * t_hit
        lead[:, 1] -= self.head_lead * qd[:, 2] * t_hit
        miss_tip = np.linalg.norm(lead, axis=-1)
        return p_aim, g.strike_tolerance + miss_aim - miss_tip

    def predict(self, obs: Any, state: Any = None, episode_start: np.ndarray | None = None,
                deterministic: bool = True) -> tuple[np.ndarray, Any]:
        """Actions (B, N_DOF) float32 in [-1, 1] (or (N_DOF,) for one observation). ``obs`` only sets the
        batch: the oracle reads its env's true state, which must be the state ``obs`` came from."""
        rows = obs["proprio"] if isinstance(obs, dict) else obs
        rows = np.asarray(rows)
        single = rows.ndim == 1
        B = 1 if single else rows.shape[0]
        if B != self.n_envs:
            raise ValueError(f"obs holds {B} envs, the oracle's env {self.n_envs}")
        if episode_start is not None:
            start = np.asarray(episode_start, dtype=bool).reshape(-1)
            if start.any():
                self.target[start] = -1
                self._restart_control(start)
        S = self.states
        q, qd = S["q"].astype(np.float64), S["qd"].astype(np.float64)
        pos, vel, alive = S["pos"].astype(np.float64), S["vel"].astype(np.float64), S["alive"].astype(np.bool_)
        head = head_position(self.model, q)
        horizon = np.inf if self.max_episode_steps is None else self.max_episode_steps
        remaining = (horizon - S["t"]) * self.dt
        half_width, leave = self._world
        target = np.empty(B, dtype=np.int64)
        value = S["value"].astype(np.float64)
        plan = make_plan(self.order, self.plan_speed, self.plan_overhead, KEEP_TOLERANCE, half_width, leave, self.dt)
        plan_targets(pos, vel, alive, value, head, remaining.astype(np.float64), self.target, self.mode == APPROACH,
                     plan, target)
        self.target = target
        idx = np.arange(B)
        has = target >= 0
        k = np.maximum(target, 0)
        p_t, v_t = pos[idx, k], vel[idx, k]
        p_t, tolerance = self._aim(q, qd, head, p_t, v_t)
        # the (aim) point's image through the exact refraction, noise-free (a point outside an image unseen)
        eyes = eye_positions(head, self.config.eye)
        uv, _, front = project(eyes, p_t[:, None, :], has[:, None], self.config.world, self._sight)
        uv = uv[:, 0]
        seen = has & front[:, 0] & ((uv >= 0.0) & (uv < self.res)).all(axis=1)
        gains = self.gains
        self.gains = dataclasses.replace(gains, strike_tolerance=tolerance)
        try:
            action = self.command(q, qd, head, has, p_t, v_t, uv, seen)
        finally:
            self.gains = gains
        return (action[0] if single else action), state
