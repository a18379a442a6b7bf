"""The README's Python snippet, run as written (after the README's install
line, which CI runs in a fresh virtual environment): it must import only
what that line installs, and run to its end."""

import os
import pathlib
import re
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parents[2]


def snippet():
    text = (ROOT / "README.md").read_text()
    install = text.index('pip install "./python[all]"')
    m = re.compile(r"```python\n(.*?)```", re.S).search(text, install)
    return m.group(1)


def test_readme_install_line_names_the_extra():
    text = (ROOT / "README.md").read_text()
    assert 'pip install "./python[all]"' in text
    pyproject = (ROOT / "python" / "pyproject.toml").read_text()
    extra = re.search(r"^all = \[(.*)\]$", pyproject, re.M).group(1)
    for mod in ("pygmo", "pandas", "gymnasium"):
        assert mod in extra


def test_readme_snippet_runs(cache_dir, tmp_path):
    code = snippet()
    env = dict(os.environ, GPUEVO_CACHE=cache_dir)
    p = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, env=env,
                       capture_output=True, text=True, timeout=900)
    assert p.returncode == 0, p.stderr[-3000:]
    # it prints the best cost and P(d_T <= 6 m) of the test
    best, p_test = map(float, p.stdout.split()[-2:])
    assert best < 0 and 0.0 <= p_test <= 1.0
