"""The committed reference policies load from their path alone and really play."""

from pathlib import Path

import numpy as np
import pytest
import yaml

from agents.policy import PolicyAgent
from envs.hunt.layout import N_DOF, obs_size
from envs.hunt.scenarios import SCENARIOS
from envs.world import WorldParams
from pipeline.agent_specs import AgentSpec
from pipeline.evaluation import evaluate_agent

MODELS = Path(__file__).resolve().parents[1] / "models"
# trained on v1: PPO's median-seed run of every tier and SAC's of its grid's four (the benchmark's grids), and SAC's
# seed-0 reference on easy, which has no SAC grid
REQUIRED = [f"ppo-{t}" for t in SCENARIOS] + [f"sac-{t}" for t in ("easy", "standard", "hard", "leaves", "canopy")]
# and every model exported since (`evaluate.py --benchmark ... --export-models models`: a median-seed run)
NAMES = sorted(set(REQUIRED) | {p.stem for p in MODELS.glob("*.zip")})


@pytest.mark.parametrize("name", NAMES)
def test_reference_model_is_committed_with_its_config_and_statistics(name):
    path = MODELS / f"{name}.zip"
    assert path.is_file(), (f"{path} missing: sac-easy from benchmarks/train_reference.sh, the others from "
                            f"evaluate.py --benchmark ... --export-models models (docs/benchmark.md)")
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


def test_each_algorithm_has_its_median_seed_model_on_every_tier_of_the_committed_results_and_it_reproduces():
    """One reference model per algorithm and tier, the median seed (or, where the median run's model
    went with its machine, the nearest run here, said in the row), replayed on other held-out seeds inside its
    committed interval."""
    import json

    from pipeline.reference_models import median_run, row_runs

    results = json.loads((MODELS.parent / "results" / "benchmark.json").read_text())
    checks = {c["model"]: c for c in results["reference_checks"]}
    rows = [r for r in results["rows"] if r["kind"] == "learned" and r["agent"] in ("ppo", "sac")]
    assert {r["agent"] for r in rows} == {"ppo", "sac"}
    for row in rows:
        label = f"{row['agent']} on {row['env']}"
        assert row.get("reference_model"), f"{label}: no reference model ({row.get('reference_note')})"
        path = MODELS.parent / row["reference_model"]
        cfg = yaml.safe_load(path.with_name(path.stem + ".config.yaml").read_text())
        assert (cfg["env"], cfg["seed"], cfg["sweep"]["name"]) == (row["env"], row["reference_seed"], row["sweep"])
        median = median_run(row_runs(results, row))["seed"]
        assert row["reference_seed"] == median or f"the median seed {median}" in row["reference_note"], label
        assert checks[row["reference_model"]]["reproduced"], f"{label}: {checks[row['reference_model']]}"
