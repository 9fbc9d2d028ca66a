"""The three scenario tiers: their one definition (`envs/__init__.py` registers an id for each).

* easy: one static insect near the start, no pixel noise (refraction is physics: always on).
* standard: 1-3 slowly moving insects, 0.5 px noise and quantization.
* hard: 2-5 faster insects that climb and dive and may leave the arena for good, 1 px noise, a wider
  arena, and a heavier, larger (so draggier) tongue tip.
"""

from __future__ import annotations

SCENARIOS: dict[str, dict] = {
    "easy": {
        "id": "AmphibianHuntEasy-v1",
        "max_episode_steps": 500,  # 10 s at 50 Hz
        "params": {
            "n_insects": (1, 1), "speed": (0.0, 0.0), "arena_half_width": 0.2,
            "pixel_noise": 0.0, "quantize": False,
        },
    },
    "standard": {
        "id": "AmphibianHunt-v1",
        "max_episode_steps": 1000,  # 20 s
        "params": {
            "n_insects": (1, 3), "speed": (0.0, 0.03), "arena_half_width": 0.4,
            "pixel_noise": 0.5, "quantize": True,
        },
    },
    "hard": {
        "id": "AmphibianHuntHard-v1",
        "max_episode_steps": 1500,  # 30 s
        "params": {
            "n_insects": (2, 5), "speed": (0.03, 0.10), "climb_speed": 0.02, "arena_half_width": 0.5,
            "boundary": "leave", "pixel_noise": 1.0, "quantize": True,
            "creature": {"m2": 0.003, "tip_radius": 0.0087},  # 3 g at 1100 kg/m^3
        },
    },
}
