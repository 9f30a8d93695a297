import os
import shutil
from pathlib import Path

import pytest

MESHES = Path(__file__).resolve().parent / "meshes"


@pytest.fixture
def real_meshes() -> Path:
    """The real CAD meshes shipped with the tests (trimesh's test models, tests/meshes)."""
    return MESHES


@pytest.fixture(scope="module")
def chromium(tmp_path_factory):
    """A headless Chromium of the report tests (tests/report_fixtures.py), one per module."""
    from report_fixtures import Chromium
    exe = shutil.which("chromium")
    if exe is None:
        pytest.skip("chromium is not installed (Debian package 'chromium')")
    browser = Chromium(exe, tmp_path_factory.mktemp("chromium-profile"))
    yield browser
    browser.close()


os.environ.setdefault("MPLBACKEND", "Agg")
