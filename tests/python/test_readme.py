"""The README's promises: its fmpy example runs as written and drives the truck, and the FMU tables of
docs/fmu-interface.md are the committed model descriptions, rendered."""

import os
import re
import subprocess
import sys

from fmu_tables import DOC, REPO_ROOT, generated_block, render


def test_fmu_tables_match_the_model_descriptions():
    assert generated_block(DOC.read_text()) == render(), \
        "docs/fmu-interface.md is stale: run `python tests/python/fmu_tables.py`"


def test_the_readme_fmpy_example_runs_and_follows_the_desired_speed(tmp_path):
    readme = (REPO_ROOT / "README.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", readme, re.S)
    assert len(blocks) == 1, "the README has one Python example"
    fmu_dir = os.environ.get("FMU_DIR", str(REPO_ROOT / "target" / "fmu"))
    code = blocks[0].replace('"target/fmu/', f'"{fmu_dir}/')
    result = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True,
                            timeout=300)
    assert result.returncode == 0, result.stderr
    speed_kmh = float(re.search(r"after 60 s: ([0-9.]+) km/h", result.stdout).group(1))
    assert abs(speed_kmh - 50.0) < 2.0, result.stdout
