"""Env speed: every registered AmphibianHunt id against gymnasium's MuJoCo Reacher-v5, and the physics against
MuJoCo on the same chain at equal accuracy, in one process. Writes results/performance.json.

1. Every id (both versions, the ladder's tiers at their default severity): single-env steps/s against
   Reacher-v5, and the native vector env at 1024 envs against a SyncVectorEnv of 16 Reacher-v5 (total
   env-steps/s), with the ratios; targets for the v2 ids: single >= 1.0x, vector >= 3x. All simulate 0.02 s
   per step (Reacher-v5: 2 MuJoCo steps of 0.01 s) with pre-sampled uniform random actions and the
   registered wrappers of `gymnasium.make`. Runs alternate and the best of the repeats counts (noisy machine).
2. The integrator's work per env step (v1 and v2, standard tier): integrator steps, forward-dynamics
   evaluations and rejected steps, along the servo, the committed PPO policy, uniform random and bang-bang
   actions (the env's own counters, `state["physics"]`).
3. The v2 env step split, per env on one thread (1024 envs, fresh random actions each step): the integrator's
   evaluations (`CreatureModel.step` on the same states and torques without limits), contact handling
   (with limits, minus without), eyes and the features (features mode minus state mode), the rest of the
   kernel (capture checks, insects, rewards, observation), and the single env's Python (gymnasium's wrappers,
   `HuntingEnv.step`) over its kernel call.
4. MuJoCo on the same chain (`creature_mjcf` with the joint limits; water off on both sides): for each of its
   integrators the largest timestep whose worst tip error over one 20 ms step, on 1024 states under random
   and under bang-bang torques, stays within 1 mm of MuJoCo's own RK4 at 0.02 ms; the cheapest of those
   against v2's physics (ROS34PW2 at v2's tolerance, limits on, water off; its own error against our RK4
   at 0.1 ms printed beside), batched on 2 threads each and one state at a time. Target: ours >= 5x.

Run: `.venv/bin/python benchmarks/bench_env.py` (about 3 minutes on 2 cores).
"""

from __future__ import annotations

import contextlib
import json
import os
import platform
import time
import warnings
from datetime import date
from pathlib import Path

import gymnasium as gym
import mujoco
import numba
import numpy as np
from mujoco import rollout

import envs  # noqa: F401  (registers the ids)
from envs.creature import CreatureModel
from envs.creature.mjcf import creature_mjcf
from envs.hunt import HuntingEnv
from envs.hunt.layout import N_DOF
from envs.hunt.scenarios import VERSIONS, version_of

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "results" / "performance.json"
# every id this project registers (envs/__init__.py), read from gymnasium's registry
IDS = [spec.id for spec in gym.registry.values() if spec.entry_point == "envs.hunt.env:HuntingEnv"]
TARGETS = {"single": 1.0, "vector": 3.0, "mujoco": 5.0}  # v2's bars
V2 = VERSIONS[2]
POSITION_BAR = 1e-3  # m: the tip error allowed over one 20 ms step (the convergence test's)
N_SINGLE = 200  # states stepped one call each for the single-state timings


def steps_per_s(env, actions: np.ndarray, vector: bool = False) -> float:
    env.reset(seed=0)
    t = time.perf_counter()
    for a in actions:
        _, _, term, trunc, _ = env.step(a)
        if not vector and (term or trunc):
            env.reset()
    n = len(actions) * (env.num_envs if vector else 1)
    return n / (time.perf_counter() - t)


def best_of(f, repeats: int) -> float:
    """The shortest of ``repeats`` timings of f(), s."""
    out = np.inf
    for _ in range(repeats):
        t = time.perf_counter()
        f()
        out = min(out, time.perf_counter() - t)
    return out


def make(env_id: str, **kwargs):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # gymnasium's note that v1 has a newer version
        return gym.make(env_id, **kwargs)


def make_vec(env_id: str, n: int):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point")


def env_speeds(repeats: int) -> dict:
    rng = np.random.default_rng(0)
    reacher = gym.make("Reacher-v5")
    vr = gym.make_vec("Reacher-v5", num_envs=16, vectorization_mode="sync")
    a_r = rng.uniform(-1, 1, (4000, 2)).astype(np.float32)
    va_r = rng.uniform(-1, 1, (500, 16, 2)).astype(np.float32)
    a_h = rng.uniform(-1, 1, (2000, N_DOF)).astype(np.float32)
    va_h = rng.uniform(-1, 1, (20, 1024, N_DOF)).astype(np.float32)
    hunts = {i: make(i) for i in IDS}
    vecs = {i: make_vec(i, 1024) for i in IDS}
    for i in IDS:  # compile and warm up
        steps_per_s(hunts[i], a_h[:100])
        steps_per_s(vecs[i], va_h[:2], vector=True)
    best = {k: 0.0 for k in ("reacher", "reacher_sync", *IDS, *(f"{i}/vec" for i in IDS))}
    for _ in range(repeats):
        best["reacher"] = max(best["reacher"], steps_per_s(reacher, a_r))
        best["reacher_sync"] = max(best["reacher_sync"], steps_per_s(vr, va_r, vector=True))
        for i in IDS:
            best[i] = max(best[i], steps_per_s(hunts[i], a_h))
            best[f"{i}/vec"] = max(best[f"{i}/vec"], steps_per_s(vecs[i], va_h, vector=True))
    print(f"{'env':46s} {'steps/s':>12s} {'ratio':>7s} target (v2)")
    print(f"{'Reacher-v5, single env':46s} {best['reacher']:12,.0f}")
    print(f"{'Reacher-v5 SyncVectorEnv, 16':46s} {best['reacher_sync']:12,.0f}")
    rows = {}
    for i in IDS:
        single, vec = best[i] / best["reacher"], best[f"{i}/vec"] / best["reacher_sync"]
        t1, t2 = (f">= {TARGETS['single']:g}", f">= {TARGETS['vector']:g}") if version_of(i) == 2 else ("", "")
        print(f"{i + ', single env':46s} {best[i]:12,.0f} {single:7.2f} {t1}")
        print(f"{i + ' native vector env, 1024':46s} {best[f'{i}/vec']:12,.0f} {vec:7.2f} {t2}")
        rows[i] = {"single_steps_per_s": best[i], "single_ratio": single,
                   "vector_steps_per_s": best[f"{i}/vec"], "vector_ratio": vec}
    return {"reacher_single_steps_per_s": best["reacher"], "reacher_sync16_steps_per_s": best["reacher_sync"],
            "ids": rows}


def _policy(name: str, env, rng):
    if name == "servo":
        from agents import VisualServoAgent

        agent = VisualServoAgent.from_env(env)
        return lambda obs, start: agent.predict(obs, episode_start=np.array([start]))[0]
    if name == "ppo":
        from agents.policy import PolicyAgent

        policy = PolicyAgent.load(ROOT / "models" / "ppo-standard.zip")
        return lambda obs, start: policy.predict(obs[None])[0][0]
    if name == "random":
        return lambda obs, start: rng.uniform(-1, 1, N_DOF)
    return lambda obs, start: np.sign(rng.uniform(-1, 1, N_DOF))


def work_per_step(steps: int = 600) -> dict:
    """Integrator steps, evaluations and rejections per env step on the standard tier, by policy."""
    out: dict = {}
    print(f"\nintegrator work per env step (standard tier, {steps} env steps each)")
    print(f"{'':8s} {'policy':8s} {'steps':>7s} {'evals':>7s} {'rejected':>9s}")
    for version in (1, 2):
        for name in ("servo", "ppo", "random", "bang"):
            env = HuntingEnv("standard", **VERSIONS[version])
            act = _policy(name, env, np.random.default_rng(3))
            obs, _ = env.reset(seed=3)
            total = np.zeros(3)
            start = True
            for _ in range(steps):
                obs, _, term, trunc, _ = env.step(act(obs, start))
                start = False
                if term or trunc:  # the counters are the episode's
                    p = env.state["physics"]
                    total += (p["steps"], p["evaluations"], p["rejected"])
                    obs, _ = env.reset()
                    start = True
            p = env.state["physics"]
            total += (p["steps"], p["evaluations"], p["rejected"])
            s, e, r = total / steps
            print(f"v{version:<7d} {name:8s} {s:7.2f} {e:7.1f} {r:9.2f}")
            out[f"v{version}/{name}"] = {"steps": s, "evaluations": e, "rejected": r}
    return out


def step_split(repeats: int) -> dict:
    """The v2 env step's cost per env on one thread, split (module docstring, item 3), us."""
    rng = np.random.default_rng(1)
    n = 1024
    vecs = {mode: gym.make_vec("AmphibianHunt-v2", num_envs=n, vectorization_mode="vector_entry_point",
                               obs_mode=mode) for mode in ("features", "state")}
    acts = rng.uniform(-1, 1, (10, n, N_DOF))
    for v in vecs.values():
        v.reset(seed=0)
        for a in acts[:5]:
            v.step(a.astype(np.float32))
    batch = vecs["features"].unwrapped._batch
    q, qd = batch.S["q"].copy(), batch.S["qd"].copy()
    tau = acts[5] * np.asarray(batch.config.tau_limit)
    model = CreatureModel(batch.config.creature)
    threads = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        def env_steps(mode):
            v = vecs[mode]
            b, rngs = v.unwrapped._batch, v.unwrapped._rngs
            saved = b.S.copy()

            def run():
                b.S[:] = saved
                for a in acts[5:]:  # fresh torques each step, as a policy's
                    b.step(a, rngs)
            return best_of(run, repeats) / (len(acts) - 5) / n

        kernel = env_steps("features")
        no_eyes = env_steps("state")
        dyn = lambda lim: best_of(lambda: model.step(q, qd, tau, 0.02, V2["physics_substeps"],  # noqa: E731
                                                     method="rosw", tol=V2["integrator_tol"], limits=lim),
                                  repeats) / n
        free, limited = dyn(False), dyn(True)
    finally:
        numba.set_num_threads(threads)
    single = make("AmphibianHunt-v2")
    a_h = rng.uniform(-1, 1, (2000, N_DOF)).astype(np.float32)
    steps_per_s(single, a_h[:100])
    wrapped = 1.0 / max(steps_per_s(single, a_h) for _ in range(repeats))
    u = single.unwrapped
    u.reset(seed=0)
    b, rngs = u._batch, u._rngs
    one = np.zeros((1, N_DOF))

    def kernel_only():
        u.reset(seed=0)
        for a in a_h:
            one[0] = a
            b.step(one, rngs)
    kernel_one = best_of(kernel_only, repeats) / len(a_h)
    split = {"evaluations_us": 1e6 * free, "contacts_us": 1e6 * (limited - free),
             "eyes_and_features_us": 1e6 * (kernel - no_eyes),
             "captures_insects_rewards_observation_us": 1e6 * (no_eyes - limited),
             "kernel_us": 1e6 * kernel, "single_kernel_call_us": 1e6 * kernel_one,
             "single_python_us": 1e6 * (wrapped - kernel_one), "single_total_us": 1e6 * wrapped}
    print("\nv2 env step split, per env on one thread (1024 envs; us):")
    for k, v in split.items():
        print(f"  {k:42s} {v:7.1f}")
    return split


@contextlib.contextmanager
def _quiet_stderr():
    """MuJoCo prints a warning per diverging rollout (explicit RK4 at 1 ms and more): kept off the report."""
    saved = os.dup(2)
    with open(os.devnull, "w") as null:
        os.dup2(null.fileno(), 2)
        try:
            yield
        finally:
            os.dup2(saved, 2)
            os.close(saved)


def _mj_states(m, q, qd):
    state = np.zeros((len(q), mujoco.mj_stateSize(m, mujoco.mjtState.mjSTATE_FULLPHYSICS)))
    state[:, 1:1 + N_DOF], state[:, 1 + N_DOF:1 + 2 * N_DOF] = q, qd  # FULLPHYSICS = (time, qpos, qvel, ...)
    return state


def _mj_run(params, integrator: str, h: float, q, qd, tau, threads: int = 2):
    """One 20 ms step of every state in MuJoCo at timestep h; returns (final qpos, timed callable)."""
    m = mujoco.MjModel.from_xml_string(creature_mjcf(params, timestep=h, limits=True, integrator=integrator))
    nstep = int(round(0.02 / h))
    datas = [mujoco.MjData(m) for _ in range(threads)]
    state = _mj_states(m, q, qd)
    ctrl = np.repeat(tau[:, None, :], nstep, axis=1)
    spec = mujoco.mjtState.mjSTATE_QFRC_APPLIED.value
    run = lambda: rollout.rollout(m, datas, state, ctrl, control_spec=spec, nstep=nstep)  # noqa: E731
    out, _ = run()
    return out[:, -1, 1:1 + N_DOF], run


def mujoco_ratio(repeats: int) -> dict:
    rng = np.random.default_rng(2)
    n = 1024
    vec = make_vec("AmphibianHunt-v2", n)
    vec.reset(seed=0)
    for _ in range(20):
        vec.step(rng.uniform(-1, 1, (n, N_DOF)).astype(np.float32))
    cfg = vec.unwrapped._batch.config
    q, qd = vec.unwrapped._batch.S["q"].copy(), vec.unwrapped._batch.S["qd"].copy()
    limit = np.asarray(cfg.tau_limit)
    torques = {"random": rng.uniform(-1, 1, (n, N_DOF)) * limit,
               "bang": np.sign(rng.uniform(-1, 1, (n, N_DOF))) * limit}
    model = CreatureModel(cfg.creature)
    tip = model.tip_position
    refs = {k: _mj_run(cfg.creature, "RK4", 2e-5, q, qd, t)[0] for k, t in torques.items()}
    ours_ref = {k: model.step(q, qd, t, 0.02, 200, water=False)[0] for k, t in torques.items()}
    print("\nMuJoCo on the same chain (limits on, water off): worst tip error over one 20 ms step vs its RK4 "
          "at 0.02 ms, mm")
    settings = {}
    for integrator in ("Euler", "implicitfast", "RK4"):
        for h in (2e-3, 1e-3, 5e-4, 2.5e-4, 1.25e-4, 1e-4, 5e-5):
            with _quiet_stderr():
                ends = {k: _mj_run(cfg.creature, integrator, h, q, qd, t)[0] for k, t in torques.items()}
            err = max(float(np.nan_to_num(np.linalg.norm(tip(ends[k]) - tip(refs[k]), axis=-1), nan=np.inf).max())
                      for k in torques)
            print(f"  {integrator:12s} h = {1e3 * h:6.3f} ms: {1e3 * err:9.3f}")
            if err <= POSITION_BAR:
                settings[integrator] = (h, err)
                break
    # the cheapest setting that meets the bar, timed batched (2 threads) and one state at a time (the first
    # N_SINGLE states, each in its own call)
    timed = {}
    for integrator, (h, err) in settings.items():
        t = torques["random"]
        _, run = _mj_run(cfg.creature, integrator, h, q, qd, t)
        ones = [_mj_run(cfg.creature, integrator, h, q[i:i + 1], qd[i:i + 1], t[i:i + 1], threads=1)[1]
                for i in range(N_SINGLE)]
        timed[integrator] = {"timestep_s": h, "worst_tip_error_m": err, "batch_us_per_state": 1e6 * best_of(
            run, repeats) / n, "single_us": 1e6 * best_of(lambda o=ones: [r() for r in o], repeats) / N_SINGLE}
    cheapest = min(timed, key=lambda k: timed[k]["batch_us_per_state"])
    ours_err = max(float(np.linalg.norm(tip(model.step(q, qd, t, 0.02, V2["physics_substeps"], water=False,
                                                       method="rosw", tol=V2["integrator_tol"])[0])
                                        - tip(ours_ref[k]), axis=-1).max()) for k, t in torques.items())
    t = torques["random"]
    step = lambda qq, vv, tt: model.step(qq, vv, tt, 0.02, V2["physics_substeps"], water=False,  # noqa: E731
                                         method="rosw", tol=V2["integrator_tol"])
    step(q, qd, t)
    ours_batch = 1e6 * best_of(lambda: step(q, qd, t), repeats) / n
    ours_single = 1e6 * best_of(lambda: [step(q[i], qd[i], t[i]) for i in range(N_SINGLE)], repeats) / N_SINGLE
    mj = timed[cheapest]
    out = {"mujoco_version": mujoco.__version__, "settings": timed, "cheapest": cheapest,
           "ours_worst_tip_error_m": ours_err, "ours_batch_us_per_state": ours_batch, "ours_single_us": ours_single,
           "ratio_batch": mj["batch_us_per_state"] / ours_batch, "ratio_single": mj["single_us"] / ours_single}
    print(f"MuJoCo's cheapest within 1 mm: {cheapest} at {1e3 * mj['timestep_s']:g} ms "
          f"({1e3 * mj['worst_tip_error_m']:.3f} mm): {mj['batch_us_per_state']:.1f} us/state batched (2 threads), "
          f"{mj['single_us']:.1f} us one state")
    print(f"ours (v2, ROS34PW2, worst tip error {1e3 * ours_err:.3f} mm against our RK4 at 0.1 ms): "
          f"{ours_batch:.1f} us/state batched (2 threads), {ours_single:.1f} us one state")
    print(f"ratio ours / MuJoCo: batched {out['ratio_batch']:.2f}, single {out['ratio_single']:.2f} "
          f"(target >= {TARGETS['mujoco']:g})")
    return out


def main(repeats: int = 3) -> None:
    result = {"date": date.today().isoformat(), "machine": f"{platform.machine()}, {numba.config.NUMBA_NUM_THREADS} "
              f"cores", "python": platform.python_version(), "numba": numba.__version__, "targets": TARGETS,
              "v2_physics": V2}
    result["envs"] = env_speeds(repeats)
    result["work_per_step"] = work_per_step()
    result["step_split_v2"] = step_split(repeats)
    result["mujoco"] = mujoco_ratio(repeats)
    OUT.write_text(json.dumps(result, indent=1) + "\n")
    print(f"\nwrote {OUT.relative_to(ROOT)}")


if __name__ == "__main__":
    main()
