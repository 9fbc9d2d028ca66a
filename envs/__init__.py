"""AmphibianHunt environments. Importing this package registers the gymnasium ids:

``AmphibianHunt-v1`` (standard), ``AmphibianHuntEasy-v1`` and ``AmphibianHuntHard-v1``, and the assumption
ladder's tiers (``AmphibianHuntErratic-v1``, ...: each takes ``severity`` in [0, 1]), each with a
``max_episode_steps`` and a native ``vector_entry_point``; so ``gymnasium.make("envs:AmphibianHunt-v1")`` and
``gymnasium.make_vec("AmphibianHunt-v1", num_envs=N, vectorization_mode="vector_entry_point")`` work. All of
them come from the one table `envs.hunt.scenarios.SCENARIOS`.
"""

from gymnasium.envs.registration import register, registry

from . import kernel_cache

kernel_cache.install()  # before any kernel module is imported: numba binds a kernel's cache when it decorates it

from .hunt.scenarios import SCENARIOS  # noqa: E402

for _tier, _spec in SCENARIOS.items():
    if _spec["id"] not in registry:
        register(
            id=_spec["id"],
            entry_point="envs.hunt.env:HuntingEnv",
            vector_entry_point="envs.hunt.vector:HuntingVectorEnv",
            max_episode_steps=_spec["max_episode_steps"],
            kwargs={"scenario": _tier},
        )


def __getattr__(name: str):
    if name in ("HuntingEnv", "HuntingVectorEnv", "HuntConfig"):
        from . import hunt

        return getattr(hunt, name)
    raise AttributeError(name)
