"""The README's Python example runs as shown (from the repository root)."""

import os
import re


def test_the_readme_python_block_runs(repo):
    text = (repo / "README.md").read_text()
    block = re.search(r"```python\n(.*?)```", text, re.S).group(1)
    cwd = os.getcwd()
    os.chdir(repo)
    try:
        scope = {}
        exec(compile(block, "README.md", "exec"), scope)
    finally:
        os.chdir(cwd)
    assert scope["u_log"].shape == scope["y_log"].shape
    assert "ddfl" in scope["runs"]
