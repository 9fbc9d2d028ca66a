"""The error every bad input becomes: a bad model, config file, override or flag (the CLIs print its one line
and exit with code 2). A ValueError, so library callers can catch either."""


class ConfigError(ValueError):
    """A bad model, hyperparameter file, override or flag, named in the message."""
