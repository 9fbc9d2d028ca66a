"""The creature: DH kinematics, Jacobians and Lagrange-Euler dynamics (seed report, SI units)."""

from .model import CreatureModel, seed_report_model
from .params import CreatureParams, seed_report_params
from .table import CREATURE_DH, JOINT_NAMES, JOINTS, Q_AIM_LEFT, Q_REST, Q_STRIKE


def seed_report_symbolic():  # noqa: ANN201 - lazy: sympy is only needed for the derivation
    """The report's 8-coordinate symbolic ^0A_8, D and g (see `envs.creature.symbolic`)."""
    from .symbolic import seed_report_symbolic as _impl

    return _impl()


__all__ = [
    "CREATURE_DH", "JOINTS", "JOINT_NAMES", "Q_AIM_LEFT", "Q_REST", "Q_STRIKE", "CreatureModel",
    "CreatureParams", "seed_report_model", "seed_report_params", "seed_report_symbolic",
]
