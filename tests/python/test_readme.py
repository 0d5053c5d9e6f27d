"""The README's Python one-liners run as documented (in a folder holding demo/ as `hopnav demo`
leaves it: body.obj, body.h5, scenarios.toml)."""
import os
import re
import subprocess
import sys

from conftest import SOURCE


def test_readme_one_liners(generated):
    readme = (SOURCE / "README.md").read_text()
    lines = [m.group(1) for m in re.finditer(r'^python3 -c "(import hopnav;.*)"$', readme, re.M)]
    assert len(lines) >= 3, "the README lost its Python one-liners"
    for code in lines:
        p = subprocess.run([sys.executable, "-c", code], cwd=generated["root"], capture_output=True, text=True, env=dict(os.environ))
        assert p.returncode == 0, f"{code}\n{p.stderr}"
        assert p.stdout.strip(), code


def test_tabular_example_runs(generated):
    script = SOURCE / "docs" / "examples" / "tabular_q_hopenv.py"
    demo = generated["demo"]
    p = subprocess.run([sys.executable, str(script), str(demo / "body.h5"), f"{demo / 'scenarios.toml'}:flat", "--anchors", "16", "--train", "20",
                        "--eval", "20"], capture_output=True, text=True, env=dict(os.environ))
    assert p.returncode == 0, p.stderr
    assert "| tabular Q (HopEnv) |" in p.stdout and "| heuristic |" in p.stdout
