"""The shipped FMUs carry linux64 and win64 binaries (`bash tools/cross.sh`, docs/platforms.md) and fmpy accepts
them as they are: its platform list and its validation of the multi-platform files."""

import pytest
from fmpy import supported_platforms
from fmpy.validation import validate_fmu

from conftest import fmu_path


@pytest.mark.parametrize("name", ["Vehicle", "Driver"])
def test_fmpy_sees_linux64_and_win64_binaries(name):
    platforms = supported_platforms(str(fmu_path(name)))
    assert "linux64" in platforms and "win64" in platforms, (
        f"{name}.fmu has {platforms}: package it with `bash tools/cross.sh` (tools/test.sh does)"
    )


@pytest.mark.parametrize("name", ["Vehicle", "Driver"])
def test_fmpy_validates_the_multi_platform_fmu(name):
    path = fmu_path(name)
    assert "win64" in supported_platforms(str(path))
    assert validate_fmu(str(path)) == []
