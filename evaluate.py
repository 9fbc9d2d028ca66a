"""AmphibianHunt policy evaluation (arrives with the training loop, issue 6).

There are no policies to evaluate yet; this entry point exists so the CLI layout is stable. It exits with
code 2 and a one-line message rather than pretending to produce a report.
"""

from __future__ import annotations

import sys


def main(argv: list[str] | None = None) -> int:
    print("evaluate.py: error: no policies to evaluate yet (the env and training loop land in "
          "issues 4-6); run `make run` for the creature-model demo", file=sys.stderr)
    return 2


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
