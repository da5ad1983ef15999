# SPDX-License-Identifier: MIT
"""The walk-throughs of docs/python.md, run as written: each "## Walk-through" section's Python
blocks in order, in one fresh interpreter, in an empty directory, with the command line on PATH."""
import os
import pathlib
import re
import subprocess
import sys

import pytest

DOC = pathlib.Path(__file__).resolve().parents[2] / "docs" / "python.md"
CLI = os.environ["CSIPOS_CLI"]


def walkthroughs():
    """(heading, code) for every walk-through section of the document."""
    sections = re.split(r"^## ", DOC.read_text(), flags=re.M)[1:]
    return [(s.splitlines()[0], "\n".join(re.findall(r"```python\n(.*?)```", s, flags=re.S)))
            for s in sections if s.startswith("Walk-through")]


def test_the_document_has_its_walkthroughs():
    assert len(walkthroughs()) == 2


@pytest.mark.parametrize("heading,code", walkthroughs(), ids=lambda v: v[:40] if isinstance(v, str) else "")
def test_walkthrough_runs_as_written(tmp_path, heading, code):
    if "import torch" in code or ", torch" in code:
        pytest.importorskip("torch")
    if "Model.load" in code:
        pytest.importorskip("csipos._model", reason="csipos._model is not built (-DCSIPOS_WITH_TORCH=OFF)")
    if "matplotlib" in code:
        pytest.importorskip("matplotlib")
    env = dict(os.environ, PATH=f"{pathlib.Path(CLI).parent}:{os.environ['PATH']}")
    run = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, env=env, capture_output=True, text=True)
    print(run.stdout)
    assert run.returncode == 0, f"{heading}:\n{run.stderr}"
    if "savefig" in code:
        assert (tmp_path / "walkthrough.png").stat().st_size > 10_000
