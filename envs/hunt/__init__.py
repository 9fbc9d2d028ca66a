"""The hunting env: gymnasium env, native vector env, scenario tiers, rendering."""

from .config import HuntConfig
from .scenarios import SCENARIOS

__all__ = ["SCENARIOS", "HuntConfig", "HuntingEnv", "HuntingVectorEnv"]


def __getattr__(name: str):  # lazy: `import envs` stays light
    if name == "HuntingEnv":
        from .env import HuntingEnv

        return HuntingEnv
    if name == "HuntingVectorEnv":
        from .vector import HuntingVectorEnv

        return HuntingVectorEnv
    raise AttributeError(name)
