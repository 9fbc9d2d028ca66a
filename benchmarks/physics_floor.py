"""The physics' floor: what each integrator setting costs and how far one env step strays from the truth.

For v2's ROS34PW2 at a ladder of tolerances, and v1's fixed RK4 at a ladder of substep counts, along uniform
random and bang-bang torques on the standard, hard and erratic tiers (3 seeds x 150 env steps each): the
worst tip error of one env step against RK4 at 0.1 ms from the same state and torque (the convergence test's
reference and bar, 1 mm), the forward-dynamics evaluations and integrator steps per env step (the env's own
counters) and the physics' cost per state (`CreatureModel.step`, limits and water on, the recorded states
batched on every core). The cheapest setting within 1 mm is the floor the speed bars can be restated from.
Writes results/physics_floor.json.

Run: `.venv/bin/python benchmarks/physics_floor.py` (about 5 minutes on 2 cores).
"""

from __future__ import annotations

import json
import platform
import time
from datetime import date
from pathlib import Path

import numba
import numpy as np

from envs.creature import CreatureModel
from envs.hunt import HuntingEnv
from envs.hunt.layout import N_DOF
from envs.world.current import current_at

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "results" / "physics_floor.json"
TIERS = ("standard", "hard", "erratic")
POLICIES = ("random", "bang")
SEEDS = (11, 12, 13)
STEPS = 150
REF_SUBSTEPS = 200  # RK4 at 0.1 ms
POSITION_BAR = 1e-3  # m
SETTINGS = [("rosw", 40, tol) for tol in (5e-5, 1e-4, 2e-4, 4e-4, 7e-4, 1e-3)] + \
           [("rk4", n, 1e-4) for n in (25, 30, 40)]


def record(tier: str, policy: str, seed: int, method: str, substeps: int, tol: float) -> dict:
    env = HuntingEnv(tier, integrator=method, physics_substeps=substeps, integrator_tol=tol)
    rng = np.random.default_rng(seed)
    env.reset(seed=seed)
    rows: dict[str, list] = {k: [] for k in ("q", "qd", "tau", "q1", "flow")}
    work = np.zeros(2)
    for _ in range(STEPS):
        s = env.state
        q, qd = s["q"].copy(), s["qd"].copy()
        flow = current_at(s["current"], int(s["t"]) * env.config.control_dt)[0]
        a = rng.uniform(-1, 1, N_DOF)
        _, _, term, trunc, _ = env.step(np.sign(a) if policy == "bang" else a)
        s = env.state
        for k, v in (("q", q), ("qd", qd), ("tau", s["tau"] + s["tau_water"]), ("q1", s["q"].copy()),
                     ("flow", flow)):
            rows[k].append(v)
        if term or trunc:
            work += (s["physics"]["evaluations"], s["physics"]["steps"])
            env.reset()
    work += (env.state["physics"]["evaluations"], env.state["physics"]["steps"])
    out = {k: np.array(v) for k, v in rows.items()}
    out["work"] = work
    out["config"] = env.config
    return out


def measure(method: str, substeps: int, tol: float) -> dict:
    worst, work, n = 0.0, np.zeros(2), 0
    batch = {k: [] for k in ("q", "qd", "tau", "flow")}
    for tier in TIERS:
        for policy in POLICIES:
            for seed in SEEDS:
                tr = record(tier, policy, seed, method, substeps, tol)
                m = CreatureModel(tr["config"].creature)
                ref = m.step(tr["q"], tr["qd"], tr["tau"], 0.02, REF_SUBSTEPS, flow=tr["flow"])[0]
                err = np.linalg.norm(m.tip_position(tr["q1"]) - m.tip_position(ref), axis=-1).max()
                worst = max(worst, float(err))
                work += tr["work"]
                n += STEPS
                for k in batch:
                    batch[k].append(tr[k])
    q, qd, tau, flow = (np.concatenate(batch[k]) for k in ("q", "qd", "tau", "flow"))
    m = CreatureModel(tr["config"].creature)
    run = lambda: m.step(q, qd, tau, 0.02, substeps, flow=flow, method=method, tol=tol)  # noqa: E731
    run()
    best = min(_timed(run) for _ in range(5))
    return {"method": method, "substeps": substeps, "tol_m": tol if method == "rosw" else None,
            "worst_tip_error_m": worst, "evaluations": work[0] / n, "steps": work[1] / n,
            "us_per_state": 1e6 * best / len(q), "env_steps": n}


def _timed(f) -> float:
    t = time.perf_counter()
    f()
    return time.perf_counter() - t


def main() -> None:
    rows = []
    print(f"{'setting':22s} {'worst tip mm':>12s} {'evals':>7s} {'steps':>7s} {'us/state':>9s}")
    for method, substeps, tol in SETTINGS:
        r = measure(method, substeps, tol)
        rows.append(r)
        name = f"rosw tol {tol:g} m" if method == "rosw" else f"rk4 x {substeps}"
        flag = "" if r["worst_tip_error_m"] <= POSITION_BAR else "  over 1 mm"
        print(f"{name:22s} {1e3 * r['worst_tip_error_m']:12.3f} {r['evaluations']:7.1f} {r['steps']:7.2f} "
              f"{r['us_per_state']:9.1f}{flag}")
    within = [r for r in rows if r["worst_tip_error_m"] <= POSITION_BAR]
    floor = min(within, key=lambda r: r["evaluations"])
    result = {"date": date.today().isoformat(), "machine": f"{platform.machine()}, {numba.config.NUMBA_NUM_THREADS} "
              f"cores", "tiers": TIERS, "policies": POLICIES, "seeds": SEEDS, "steps_per_record": STEPS,
              "bar_m": POSITION_BAR, "rows": rows, "floor": floor}
    OUT.write_text(json.dumps(result, indent=1) + "\n")
    print(f"floor: {floor['method']} {floor['tol_m'] or floor['substeps']}: {floor['evaluations']:.1f} evaluations, "
          f"{floor['us_per_state']:.1f} us per state\nwrote {OUT.relative_to(ROOT)}")


if __name__ == "__main__":
    main()
