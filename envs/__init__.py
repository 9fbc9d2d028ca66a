"""AmphibianHunt environments. Importing this package registers the gymnasium ids, two versions of each tier:

``AmphibianHunt-v2`` (standard), ``AmphibianHuntEasy-v2`` and ``AmphibianHuntHard-v2``, and the assumption
ladder's tiers (``AmphibianHuntErratic-v2``, ...: each takes ``severity`` in [0, 1]), each with a
``max_episode_steps`` and a native ``vector_entry_point``; so ``gymnasium.make("envs:AmphibianHunt-v2")`` and
``gymnasium.make_vec("AmphibianHunt-v2", num_envs=N, vectorization_mode="vector_entry_point")`` work. The
``-v1`` ids keep v1's physics (fixed RK4 steps) exactly; ``-v2`` integrates with error-controlled steps
(`envs.hunt.scenarios.VERSIONS`). All of them come from the one table `envs.hunt.scenarios.SCENARIOS`.
"""

from gymnasium.envs.registration import register, registry

from . import kernel_cache

kernel_cache.install()  # before any kernel module is imported: numba binds a kernel's cache when it decorates it

from .hunt.scenarios import SCENARIOS, VERSIONS, env_id  # noqa: E402

for _tier, _spec in SCENARIOS.items():
    for _version, _physics in VERSIONS.items():
        if env_id(_tier, _version) not in registry:
            register(
                id=env_id(_tier, _version),
                entry_point="envs.hunt.env:HuntingEnv",
                vector_entry_point="envs.hunt.vector:HuntingVectorEnv",
                max_episode_steps=_spec["max_episode_steps"],
                kwargs={"scenario": _tier, **_physics},
            )

def __getattr__(name: str):
    if name in ("HuntingEnv", "HuntingVectorEnv", "HuntConfig"):
        from . import hunt

        return getattr(hunt, name)
    raise AttributeError(name)
