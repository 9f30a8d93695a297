"""A small run of validation/dynamic_tips.py: in MuJoCo, the tetrahedron resting on its
smallest face tips where the dynamic model says and ends on the face it predicts.  (The full
table over the validation parts is the script's; validation/README.md.)"""

import numpy as np
import pytest

from validation_scripts import load_script

pytest.importorskip("mujoco", reason="MuJoCo is not installed (pip install mujoco): simulator check skipped")


@pytest.fixture(scope="module")
def dt():
    module = load_script("dynamic_tips")
    return module


def test_one_tip_from_the_tetrahedrons_smallest_face_ends_where_the_model_says(dt):
    (part,) = dt.load_parts(["misc/tetrahedron"])
    faces = dt.hull_faces(part.points)
    # Resting on its smallest face (the last id) it tips at 41-58 deg and lands as the
    # model says; from the others it tips above 56 deg and often flies (validation/README.md).
    small = faces.n - 1
    rows = dt.check(part, 4, dt.SimConfig(hold_s=3.0), 1.0, np.random.default_rng(1), faces_only=[small], trusted=True)
    assert len(rows) == 4
    for face, azimuth, tilt, model, sim, _ in rows:
        assert model >= 0 and model != face, "the model predicts a tip onto another face"
        assert sim == model, f"azimuth {azimuth:.1f} deg, tilt {tilt:.2f} deg: MuJoCo ended on {sim}, the model on {model}"
