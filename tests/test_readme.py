"""The README's usage snippet runs as written, and the landing page stays a landing page (<= 90 lines)."""

import re
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"


def test_the_readme_snippet_runs_as_written():
    (code,) = re.findall(r"```python\n(.*?)```", README.read_text(), re.S)
    scope: dict = {}
    exec(compile(code, "README.md", "exec"), scope)
    assert scope["obs"].shape == scope["env"].observation_space.shape and scope["vec"].num_envs == 1024


def test_the_readme_is_a_landing_page():
    text = README.read_text()
    assert len(text.splitlines()) <= 90
    for part in ("make run", "make test", "pip install -e .", "<!-- tiers:", "<!-- headline:", "<!-- speed:",
                 "LICENSE"):
        assert part in text, part
