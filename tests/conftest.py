import numpy as np
import pytest

from envs.creature import CreatureModel, seed_report_model


@pytest.fixture(scope="session")
def model() -> CreatureModel:
    return CreatureModel()


@pytest.fixture(scope="session")
def report_model() -> CreatureModel:
    return seed_report_model()


def random_states(model: CreatureModel, n: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """n random (q, qd) inside the joint limits, q7 kept away from the seed model's singular q7 = 0."""
    rng = np.random.default_rng(seed)
    q = rng.uniform(model.q_lower, model.q_upper, size=(n, model.n_dof))
    q[:, 5] = np.where(np.abs(q[:, 5]) < 0.05, 0.3, q[:, 5])
    qd = rng.normal(scale=[0.3, 0.3, 0.3, 3.0, 0.1, 3.0, 0.5], size=(n, model.n_dof))
    return q, qd
