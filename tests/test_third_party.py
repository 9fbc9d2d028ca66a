"""Third-party clients, unmodified, on the env and the committed configs.

- RL Baselines3 Zoo (`rl_zoo3`, in the `dev` extra) trains PPO and SAC from `configs/ppo.yaml` /
  `configs/sac.yaml` as they are committed: the files are in the Zoo's format, and mean the same there as in
  train.py (observation-only VecNormalize, SB3's default activations).
- `tests/clients/ppo_continuous_action.py`, a gymnasium-1.x PPO in CleanRL's single-file style, trains on
  `gym.make("envs:AmphibianHunt-v2")` behind gymnasium's standard wrappers.

The trainers run as child processes, killed on every way out of the test.
"""

from __future__ import annotations

import inspect
import math
import os
import pickle
import re
import signal
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
CLIENT = ROOT / "tests" / "clients" / "ppo_continuous_action.py"
TIMEOUT = 300  # seconds; a fresh checkout compiles the numba kernels first (about a minute on 2 cores)
SMALL_BUFFER = {"ppo": {}, "sac": {"buffer_size": 10}}  # SAC's 300k-step replay buffer is not needed to build it
# small and fast: each algorithm's overrides of the committed hyperparameters (Zoo's `--hyperparams` syntax)
ZOO_OVERRIDES = {"ppo": ["n_envs:2", "n_steps:128", "batch_size:64", "n_epochs:2"],
                 "sac": ["n_envs:2", "learning_starts:100", "buffer_size:2000", "batch_size:64", "gradient_steps:1"]}


def run_child(args: list[str], timeout: int = TIMEOUT) -> subprocess.CompletedProcess:
    """Run ``python *args`` in the repo root; the child (and anything it started) never outlives the call."""
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    for var in ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS"):
        env.setdefault(var, "1")
    proc = subprocess.Popen([sys.executable, *args], cwd=ROOT, env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True)
    try:
        out, err = proc.communicate(timeout=timeout)
    finally:
        if proc.poll() is None:  # timed out, or the test was interrupted: kill its whole process group
            try:
                os.killpg(proc.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            proc.communicate()
    return subprocess.CompletedProcess(proc.args, proc.returncode, out, err)


def committed(algo: str, env_id: str = "AmphibianHunt-v2") -> dict:
    return yaml.safe_load((ROOT / "configs" / f"{algo}.yaml").read_text())[env_id]


@pytest.mark.parametrize("algo", ["ppo", "sac"])
def test_committed_configs_mean_the_same_in_train_py_as_in_the_zoo(algo):
    """The keys the two loaders read differently stay in step: VecNormalize's keywords and the activation."""
    from torch import nn

    from agents.policy import algo_class
    from pipeline.hyperparams import sb3_kwargs
    from pipeline.vec_env import make_vec_env

    data = yaml.safe_load((ROOT / "configs" / f"{algo}.yaml").read_text())
    from pipeline.hyperparams import check_env_kwargs

    # the Zoo's own keys (env_kwargs: its gym.make keywords); the rest go to SB3 as-is
    zoo_keys = {"n_envs", "n_timesteps", "policy", "normalize", "env_kwargs"}
    sb3_args = set(inspect.signature(algo_class(algo)).parameters)
    for env_id, hyper in data.items():
        assert not set(hyper) - zoo_keys - sb3_args, env_id
        check_env_kwargs(hyper.get("env_kwargs") or {}, env_id)  # keywords the env takes
        # nothing the Zoo would pass on uncalled (a name like `tanh`) or eval (a Python string)
        assert "activation_fn" not in (hyper.get("policy_kwargs") or {}), env_id
        assert not any(isinstance(v, str) for k, v in hyper.items() if k not in ("policy", "ent_coef")), env_id
        # the Zoo builds VecNormalize(**normalize); train.py builds VecNormalize(norm_obs=True, norm_reward=False)
        assert hyper["normalize"] == {"norm_obs": True, "norm_reward": False}, env_id
    hyper = committed(algo)
    venv = make_vec_env("AmphibianHuntEasy-v2", 8, 0, hyper["normalize"])  # 8 x 128 = PPO's batch
    try:
        assert (venv.norm_obs, venv.norm_reward) == (True, False)
        model = algo_class(algo)(hyper["policy"], venv, device="cpu", **sb3_kwargs({**hyper, **SMALL_BUFFER[algo]}))
    finally:
        venv.close()
    acts = {type(m) for m in model.policy.modules() if isinstance(m, (nn.Tanh, nn.ReLU, nn.ELU))}
    assert acts == ({nn.Tanh} if algo == "ppo" else {nn.ReLU})  # SB3's defaults: what `tanh` / `relu` named


@pytest.mark.parametrize("algo, env_id", [("ppo", "AmphibianHunt-v2"), ("sac", "AmphibianHunt-v2"),
                                           ("ppo", "AmphibianHuntDusk-v2")])  # (dusk's recipe: severity_levels)
def test_rl_zoo_trains_on_the_committed_config(algo, env_id, tmp_path):
    from stable_baselines3 import PPO, SAC

    steps = 512 if algo == "ppo" else 300
    out = run_child(["-m", "rl_zoo3.train", "--algo", algo, "--env", env_id, "--gym-packages", "envs",
                     "-conf", f"configs/{algo}.yaml", "-n", str(steps), "-f", str(tmp_path), "--seed", "0",
                     "--eval-freq", str(steps), "--eval-episodes", "1", "--device", "cpu", "--num-threads", "1",
                     "--hyperparams", *ZOO_OVERRIDES[algo]])
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-3000:]
    run = tmp_path / algo / f"{env_id}_1"
    model = (PPO if algo == "ppo" else SAC).load(run / f"{env_id}.zip", device="cpu")
    assert model.num_timesteps == steps
    assert (run / "best_model.zip").is_file() and (run / "evaluations.npz").is_file()  # its evaluation ran
    # the Zoo read our file unchanged, bar the test's overrides
    saved = dict(yaml.load((run / env_id / "config.yml").read_text(), Loader=yaml.UnsafeLoader))
    saved["normalize"].pop("gamma")  # the Zoo adds the algorithm's gamma to VecNormalize's keywords
    if algo == "sac":
        saved["policy_kwargs"].pop("use_sde")  # SB3's SAC adds use_sde to the (same) policy_kwargs dict
    expected = committed(algo, env_id)
    for pair in ZOO_OVERRIDES[algo]:
        key, value = pair.split(":")
        expected[key] = int(value)
    assert saved == expected
    with open(run / env_id / "vecnormalize.pkl", "rb") as fh:
        norm = pickle.load(fh)
    assert (norm.norm_obs, norm.norm_reward) == (True, False)  # as train.py normalizes


def test_cleanrl_style_ppo_trains_on_gymnasium_1x():
    out = run_child([str(CLIENT), "--env-id", "envs:AmphibianHunt-v2", "--seed", "1", "--num-envs", "2",
                     "--num-steps", "128", "--total-timesteps", "512", "--max-episode-steps", "100",
                     "--num-minibatches", "4", "--update-epochs", "4"])
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-3000:]
    events = [(line.split()[0], dict(re.findall(r"(\w+)=(\S+)", line))) for line in out.stdout.splitlines()
              if line.startswith(("episode ", "update "))]
    episodes = [fields for kind, fields in events if kind == "episode"]
    updates = [fields for kind, fields in events if kind == "update"]
    assert len(updates) == 2 and [int(u["global_step"]) for u in updates] == [256, 512]
    # 2 envs x 256 steps, 100-step time limit: each env finished at least 2 episodes
    assert len(episodes) >= 4 and all(1 <= int(e["length"]) <= 100 for e in episodes)
    assert all(math.isfinite(float(e["return"])) for e in episodes)
    for u in updates:
        for key in ("value_loss", "policy_loss", "entropy", "approx_kl", "clipfrac"):
            assert math.isfinite(float(u[key])), (key, u)
