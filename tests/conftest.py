import os
from pathlib import Path

import pytest

SHARED = Path(__file__).resolve().parent.parent.parent / "shared"


@pytest.fixture
def shared_meshes() -> Path:
    """The real CAD meshes beside the checkout (absent in a user's clone: skip)."""
    path = SHARED / "meshes"
    if not path.is_dir():
        pytest.skip("../shared/meshes is not present")
    return path


os.environ.setdefault("MPLBACKEND", "Agg")
