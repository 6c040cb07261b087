"""The README's Python examples run as printed (with a shorter simulation)."""

import os
import re

from conftest import ROOT


def test_readme_python_blocks_run(capsys):
    text = (ROOT / "README.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, re.S)
    assert len(blocks) >= 3
    code = "\n".join(blocks).replace("duration=20.0", "duration=1.0")
    cwd = os.getcwd()
    os.chdir(ROOT)  # the examples name urdf/rtr.urdf
    try:
        exec(compile(code, "README.md", "exec"), {})
    finally:
        os.chdir(cwd)
    assert capsys.readouterr().out.startswith("complete")
