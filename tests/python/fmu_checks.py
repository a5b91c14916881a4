"""The FMU Manipulation Toolbox's check of an FMU, shared by the tests of every FMU we ship or write."""
import shutil
import subprocess
import sys
from pathlib import Path


def fmutool_check_output(fmu, folder):
    """Runs `fmutool -input FMU -check` in `folder`; asserts the tool is there and succeeded; returns what it
    printed, for each test's own assertions."""
    # The tool sits next to this interpreter in the virtual environment, which need not be on PATH.
    fmutool = shutil.which("fmutool") or shutil.which("fmutool", path=str(Path(sys.executable).parent))
    assert fmutool, "fmutool (fmu-manipulation-toolbox) is not installed"
    result = subprocess.run([fmutool, "-input", str(fmu), "-check"], capture_output=True, text=True,
                            cwd=folder, timeout=300)
    output = result.stdout + result.stderr
    assert result.returncode == 0, output
    return output
