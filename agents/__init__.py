"""Agents: the classical visual-servo hunter (and, with issue 6, wrappers around SB3's PPO and SAC)."""

from .servo import ServoGains, VisualServoAgent

__all__ = ["ServoGains", "VisualServoAgent"]
