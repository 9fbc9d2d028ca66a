"""Agents: the classical visual-servo hunter and wrappers around SB3's PPO and SAC (issues 5 and 6)."""
