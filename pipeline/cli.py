"""What train.py and evaluate.py share before they parse anything."""

from __future__ import annotations

import errno
import warnings

WRITE_FAULTS = (errno.ENOSPC, errno.EDQUOT, errno.EROFS, errno.EACCES, errno.EPERM)  # the disk refused a write


def quiet_older_versions() -> None:
    """No gymnasium "is out of date" warning for an older env version named on the command line: there it is
    a choice (a v1 model replayed, a v1 result reproduced), and the warning would break the one-line errors.
    gymnasium is imported first: its import puts its own warning filter in front of any set before."""
    import gymnasium  # noqa: F401

    warnings.filterwarnings("ignore", message=r".*is out of date\. You should consider upgrading",
                            category=DeprecationWarning)
