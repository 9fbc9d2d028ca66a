"""The perception world: water surface, insects, two upward-looking eyes, refraction, eye images.

Pure, batched functions over a leading env axis; every random draw takes an explicit numpy Generator.
"""

from .insects import InsectState, capture, move, spawn
from .measure import StereoMeasurement, measure, optical_flow
from .optics import (
    eye_positions,
    project,
    snell_window_half_angle,
    stereo_depth_sigma,
    trace_refraction,
    triangulate,
)
from .params import N_WATER, EyeParams, WorldParams
from .reach import creature_params_for, head_position, reach_pose
from .render import background, render_eyes

__all__ = [
    "N_WATER", "EyeParams", "InsectState", "StereoMeasurement", "WorldParams", "background", "capture",
    "creature_params_for", "eye_positions", "head_position", "measure", "move",
    "optical_flow", "project", "reach_pose", "render_eyes", "snell_window_half_angle", "spawn",
    "stereo_depth_sigma", "trace_refraction", "triangulate",
]
