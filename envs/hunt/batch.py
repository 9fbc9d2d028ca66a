"""`HuntBatch`: B envs' state and buffers around the fused core; the single and the vector env share it.

Each env b draws from its own Generator (``rngs[b]``) in a fixed order: at reset its insects, then its start
pose, then (a wavy surface) its waves, then (floating leaves) its leaves, its canopy, its prey kinds,
(a current) its water's motion and (debris) its floating lookalikes; pixel noise comes in blocks of
`NOISE_BLOCK` frames, drawn when the block runs out and discarded at reset (one Generator call per 32 frames
instead of one per frame). So a batch reproduces B separately seeded single envs exactly. With erratic flight
(``flight_rate`` > 0) each frame's block row also holds the flight's standard normals (K, 4 + 3), drawn in the
same call; the Generator's state at the episode's start is kept, so `flight_noise` can hand the whole
episode's flight draws to the reachability bound.
"""

from __future__ import annotations

from collections.abc import Sequence

import gymnasium as gym
import numpy as np

from envs.creature import CreatureModel
from envs.world import InsectState, head_position, render_eyes, spawn
from envs.world.canopy import spawn_canopy
from envs.world.current import spawn_current
from envs.world.debris import debris_slots, spawn_debris
from envs.world.leaves import leaves_at, spawn_leaves
from envs.world.prey import spawn_prey
from envs.world.surface import spawn_waves, surface_at

from . import core, layout
from .config import HuntConfig
from .layout import N_DOF

NOISE_BLOCK = 32  # frames of pixel noise drawn per Generator call


# core.STATS_RECORD's fields in the order `HuntBatch.result_one` unpacks them
_STATS_ORDER = ("captures", "insects_spawned", "insects_left", "insects_lost", "energy", "first_capture_step",
                "reward", "value_caught", "value_spawned", "exhausted", "debris_taken")
if core.STATS != _STATS_ORDER:
    raise ImportError(f"envs.hunt.batch: core.STATS changed to {core.STATS}; update _STATS_ORDER and result_one")


class HuntBatch:
    def __init__(self, config: HuntConfig, n: int) -> None:
        self.config = config
        self.n = n
        self.K = config.world.max_insects
        self.model = CreatureModel(config.creature)
        self.S = np.zeros(n, dtype=core.state_dtype(self.K, core.history_frames(config)))
        self.P, self.body = core.pack(config)
        self.obs = np.zeros((n, core.obs_size(config)), dtype=np.float32)
        self._zero_noise = np.zeros((n, self.K, core.PIXEL_NOISE))
        self._sigma = config.eye.pixel_noise
        self._erratic = config.world.erratic
        self._evasive = config.world.evasive
        width = core.PIXEL_NOISE + core.FLIGHT_NOISE * self._erratic
        if self._evasive:  # evasion: the flight's normals (read with erratic flight only), the escape's 2
            width = core.EVASIVE_WIDTH
        self._flight_draws = self._erratic or self._evasive
        self._noise = np.zeros((n, NOISE_BLOCK, self.K, width)) if self._sigma > 0 or self._flight_draws else None
        self._episode_rng: list[dict | None] = [None] * n  # erratic flight: each Generator's state at reset
        self._noise_at = np.full(n, NOISE_BLOCK)  # next unused frame of each env's block
        self._all = np.arange(n)
        self._every = np.ones(n, dtype=bool)
        self._subset_noise = np.zeros((n, self.K, width if self._noise is not None else core.PIXEL_NOISE))
        self._status = np.zeros(n, dtype=np.int64)
        # views: (n,) REWARD, this step's reward terms, and (n,) STATS_RECORD, refreshed by every step and reset
        self.rew, self.stats = self.S["rew"], self.S["stats"]

    def __setstate__(self, state: dict) -> None:
        """A copy (deepcopy, pickle) gets its own S and the views of that S, not detached arrays."""
        self.__dict__.update(state)
        self.rew, self.stats = self.S["rew"], self.S["stats"]

    # ------------------------------------------------------------------ spaces
    def observation_space(self) -> gym.Space:
        cfg = self.config
        prop = gym.spaces.Box(-1.0, 1.0, (layout.PROPRIO,), dtype=np.float32)
        if cfg.obs_mode == "pixels":
            S = cfg.eye.image_size
            return gym.spaces.Dict({"eyes": gym.spaces.Box(0, 255, (2, S, S), dtype=np.uint8), "proprio": prop})
        return gym.spaces.Box(-1.0, 1.0, (core.obs_size(cfg),), dtype=np.float32)

    @staticmethod
    def action_space() -> gym.spaces.Box:
        return gym.spaces.Box(-1.0, 1.0, (N_DOF,), dtype=np.float32)

    # ------------------------------------------------------------------ dynamics
    def reset(self, idx: Sequence[int], rngs: Sequence[np.random.Generator]) -> None:
        """Reset the envs ``idx``, env idx[i] drawing from rngs[i]."""
        w, lo, hi = self.config.world, self.body["q_lower"][0], self.body["q_upper"][0]
        for b, rng in zip(idx, rngs, strict=True):
            ins = spawn(rng, w, 1)
            s = self.S[b:b + 1]
            s[0] = np.zeros((), dtype=self.S.dtype)
            s["pos"], s["vel"], s["alive"], s["spawned"] = ins.pos, ins.vel, ins.alive, ins.n_spawned
            q = np.zeros(N_DOF)
            q[0] = rng.uniform(lo[0], hi[0])
            q[1:3] = rng.uniform(-w.arena_half_width, w.arena_half_width, size=2)
            q[3] = np.pi / 2
            s["q"] = q
            if w.waves:  # then its surface's waves
                s["wave"] = spawn_waves(rng, w)
            if w.leaves:  # then its leaves
                centres, s["leaf_drift"] = spawn_leaves(rng, w)
                s["leaf"][0, :len(centres)] = centres
            if w.canopy:  # then its canopy
                s["canopy"][0, :w.n_canopy] = spawn_canopy(rng, w)
            value, s["vel"][0] = spawn_prey(rng, w, ins.vel[0], ins.alive[0])  # then (prey kinds) its prey's
            s["value"] = value
            s["value_spawned"] = value[ins.alive[0]].sum()
            if w.current:  # then (a current) its water's surge, swing and eddies
                s["current"] = spawn_current(rng, w)
            if w.debris:  # then its floating debris, in the slots past the insects'
                slots = debris_slots(w)
                s["pos"][0, slots], drift = spawn_debris(rng, w)
                s["vel"][0, slots] = drift
                s["debris"][0, slots] = 1
            s["first_capture_t"] = -1
            self._noise_at[b] = NOISE_BLOCK  # a fresh episode starts a fresh block
            if self._erratic:  # the episode's noise is what the Generator draws from here on
                self._episode_rng[b] = rng.bit_generator.state
            noise = self._next_noise(np.array([b]), [rng])
            core.observe(s, noise, self.P, self.body, self.obs[b:b + 1])

    def _next_noise(self, idx: np.ndarray, rngs: Sequence[np.random.Generator]) -> np.ndarray:
        """This frame's pixel noise (len(idx), K, 4) for envs idx, env idx[i] drawing from rngs[i]."""
        if self._noise is None:
            return self._zero_noise[:len(idx)]
        if len(idx) == 1:  # the single env's path, without fancy indexing
            b = int(idx[0])
            at = int(self._noise_at[b])
            if at >= NOISE_BLOCK:
                self._refill(b, rngs[0])
                at = 0
            self._noise_at[b] = at + 1
            return self._noise[b, at][None]
        at = self._noise_at[idx]
        for i in np.flatnonzero(at >= NOISE_BLOCK):
            self._refill(idx[i], rngs[i])
            at[i] = 0
        self._noise_at[idx] = at + 1
        return self._noise[idx, at]

    def _refill(self, b: int, rng: np.random.Generator) -> None:
        """Draw env b's next NOISE_BLOCK frames of pixel noise (and flight normals) in one Generator call."""
        rng.standard_normal(out=self._noise[b])
        if self._flight_draws:
            self._noise[b, ..., :core.PIXEL_NOISE] *= self._sigma
        else:
            self._noise[b] *= self._sigma

    def flight_noise(self, idx: Sequence[int], steps: int) -> np.ndarray:
        """(len(idx), steps, K, 3): the standard normals that erratic flight takes in steps 1..steps of the
        current episode of envs idx, the ones the env draws (replayed from each Generator's state at the
        episode's start; the envs' Generators are untouched). Zeros without erratic flight."""
        out = np.zeros((len(idx), steps, self.K, core.FLIGHT_NOISE))
        if not self._erratic:
            return out
        blocks = -(-(steps + 1) // NOISE_BLOCK)  # frame 0 is the reset's observation
        for i, b in enumerate(idx):
            state = self._episode_rng[b]
            if state is None:
                raise ValueError(f"env {b} was never reset: it has no episode")
            g = np.random.Generator(getattr(np.random, state["bit_generator"])())
            g.bit_generator.state = state
            frames = g.standard_normal((blocks * NOISE_BLOCK, self.K, self._noise.shape[-1]))
            out[i] = frames[1:steps + 1, :, core.PIXEL_NOISE:core.PIXEL_NOISE + core.FLIGHT_NOISE]
        return out

    def step(self, actions: np.ndarray, rngs: Sequence[np.random.Generator],
             active: np.ndarray | None = None) -> None:
        """Step the envs (all, or those where ``active``); results land in obs / rew / S.

        ``actions`` (n, N_DOF) float64; the kernel clips it and rejects NaN/inf.
        """
        if active is None or active.all():
            noise = self._next_noise(self._all, rngs)
            self._run(actions, noise, self._every)
            return
        idx = np.flatnonzero(active)
        noise = self._subset_noise
        noise[idx] = self._next_noise(idx, [rngs[i] for i in idx])  # the others' rows are not read
        self._run(actions, noise, np.ascontiguousarray(active, dtype=bool))

    def _run(self, actions, noise, active) -> None:
        status, b = core.step(self.S, actions, noise, self.P, self.body, self.obs, self._status, active)
        if status == 0:
            return
        if not np.isfinite(actions[b]).all():
            raise ValueError(f"action contains NaN or inf (env {b}): {actions[b].tolist()}")
        raise ValueError(f"physics failed in env {b} (status {status}): state q = {self.S[b]['q'].tolist()}")

    # ------------------------------------------------------------------ views
    def terminated(self) -> np.ndarray:
        """Every insect is caught or lost (nothing left to hunt), or the creature's stamina is spent."""
        return (self.S["left"] == 0) | (self.S["tired"] > 0)

    def observations(self, idx: slice | np.ndarray = slice(None)):
        """Observations of the envs ``idx`` in the configured mode (float32 / Dict for pixels)."""
        obs = self.obs[idx].copy()
        if self.config.obs_mode != "pixels":
            return obs
        S = self.S[idx]
        # the eyes see the floating debris as they see insects
        ins = InsectState(S["pos"], S["vel"], (S["alive"] | S["debris"]).astype(bool), S["spawned"])
        head = head_position(self.model, S["q"])
        t = S["t"]
        lag = int(self.P["lag"][0])
        if lag > 0:  # the eyes' latency: the frame lag steps back, from the kernel's ring (`core._remember`)
            t, slot = core.seen_frame(t, lag)
            rows = np.arange(len(S))
            head = S["seen_head"][rows, slot]
            ins = InsectState(S["seen_pos"][rows, slot], ins.vel, S["seen_alive"][rows, slot].astype(bool),
                              ins.n_spawned)
        w, time = self.config.world, t * self.config.control_dt
        surface = surface_at(S["wave"], self.P["wave_omega"][0], time) if w.waves else None
        leaves = leaves_at(S["leaf"][:, :w.n_leaves], S["leaf_drift"], time) if w.leaves else None
        canopy = S["canopy"][:, :w.n_canopy] if w.canopy else None
        return {"eyes": render_eyes(head, ins, w, self.config.eye, surface, leaves, canopy), "proprio": obs}

    def infos(self, idx: slice | np.ndarray = slice(None)) -> dict[str, np.ndarray]:
        S = self.S[idx]
        info = {name: S["rew"][name].copy() for name in core.REWARD_TERMS}
        info.update(
            captures=S["captures"].copy(), insects_spawned=S["spawned"].copy(), insects_left=S["left"].copy(),
            insects_lost=S["lost"].copy(), is_success=S["captures"] == S["spawned"], energy=S["energy"].copy(),
            first_capture_step=S["first_capture_t"].copy(), value_caught=S["value_caught"].copy(),
            value_spawned=S["value_spawned"].copy(), exhausted=S["tired"] > 0, debris_taken=S["debris_taken"].copy(),
        )
        return info

    def info_one(self, b: int) -> dict[str, float | int | bool]:
        """The same as `infos` for one env, as Python scalars (the single env's fast path)."""
        return self.result_one(b)[2]

    def result_one(self, b: int) -> tuple[float, bool, dict[str, float | int | bool]]:
        """Env b's (reward, terminated, info) from one read of its records (the single env's step)."""
        (captures, spawned, left, lost, energy, first, reward, value_caught, value_spawned, exhausted,
         debris) = self.stats[b].tolist()  # in _STATS_ORDER
        info = dict(zip(core.REWARD_TERMS, self.rew[b].tolist(), strict=True))
        info.update(captures=int(captures), insects_spawned=int(spawned), insects_left=int(left),
                    insects_lost=int(lost), is_success=captures == spawned, energy=energy,
                    first_capture_step=int(first), value_caught=value_caught, value_spawned=value_spawned,
                    exhausted=exhausted > 0, debris_taken=int(debris))
        return reward, left == 0 or exhausted > 0, info
