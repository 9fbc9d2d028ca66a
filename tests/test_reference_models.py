"""The committed reference policies load from their path alone and really play."""

from pathlib import Path

import numpy as np
import pytest
import yaml

from agents.policy import PolicyAgent
from envs.hunt.layout import N_DOF, obs_size
from envs.hunt.scenarios import BASE_TIERS, SCENARIOS
from envs.world import WorldParams
from pipeline.evaluation import AgentSpec, evaluate_agent

MODELS = Path(__file__).resolve().parents[1] / "models"
# trained on v1: PPO's median-seed run of every tier (issue 15's grids), SAC's seed-0 references on the base tiers
REQUIRED = [f"ppo-{t}" for t in SCENARIOS] + [f"sac-{t}" for t in BASE_TIERS]
# and every model exported since (`evaluate.py --benchmark ... --export-models models`: a median-seed run)
NAMES = sorted(set(REQUIRED) | {p.stem for p in MODELS.glob("*.zip")})


@pytest.mark.parametrize("name", NAMES)
def test_reference_model_is_committed_with_its_config_and_statistics(name):
    path = MODELS / f"{name}.zip"
    assert path.is_file(), (f"{path} missing: SAC's from benchmarks/train_reference.sh, PPO's from evaluate.py "
                            f"--benchmark ... --export-models models (docs/benchmark.md)")
    cfg = yaml.safe_load((MODELS / f"{name}.config.yaml").read_text())
    assert cfg["algo"] == name.split("-")[0]
    agent = PolicyAgent.load(path)
    assert agent.obs_rms is not None  # the VecNormalize statistics were found beside the model
    obs = np.zeros((3, obs_size("features", WorldParams().max_insects)), dtype=np.float32)
    action, _ = agent.predict(obs)
    assert action.shape == (3, N_DOF) and np.isfinite(action).all()


@pytest.mark.parametrize("algo", ["ppo", "sac"])
def test_the_standard_reference_hunts(algo):
    # 16 episodes on seeds no training or report used; both catch 0.98-1.0 on the 200 held-out ones
    row = evaluate_agent(AgentSpec(algo, algo, MODELS / f"{algo}-standard.zip"), "AmphibianHunt-v1", 16, 4242)
    assert row["capture_rate"] >= 0.9
