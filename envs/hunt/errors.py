"""The env's own exception types: a leaf module, so the config and the scenario tables can both raise them."""


class UnknownParameterError(TypeError, ValueError):
    """An unknown keyword: a ValueError naming it, and the TypeError Python raises for unexpected keywords
    (what libraries such as TorchRL probe for when they try optional arguments like ``frameskip``)."""
