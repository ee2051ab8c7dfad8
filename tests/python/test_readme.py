"""The README's Python examples run as written (from the repository root)."""

import os
import re
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]


def test_readme_python_examples_run_and_give_finite_results():
    blocks = re.findall(r"```python\n(.*?)```", (ROOT / "README.md").read_text(), re.S)
    assert blocks, "the README has no python example"
    cwd = os.getcwd()
    os.chdir(ROOT)
    try:
        for code in blocks:
            env = {}
            exec(compile(code, "README.md", "exec"), env)
            result = env["result"]
            for name in result.dtype.names:
                assert np.all(np.isfinite(result[name])), name
            # robot 2 with its default armature: M positive definite at the Table 4.1 start
            assert np.all(result["min_eig_M"] > 0)
    finally:
        os.chdir(cwd)
