"""Random convex parts for property tests."""
import numpy as np
from hypothesis import strategies as st

from analyzer.shapes import random_polytope


@st.composite
def random_parts(draw, min_points: int = 6, max_points: int = 12):
    """(vertices, com): a random convex polytope and a random interior centre of mass."""
    seed = draw(st.integers(0, 2**32 - 1))
    n = draw(st.integers(min_points, max_points))
    rng = np.random.default_rng(seed)
    pts = random_polytope(rng, n)
    w = rng.dirichlet(np.ones(n))
    shrink = rng.uniform(0.05, 0.9)
    com = pts.mean(axis=0) * (1 - shrink) + shrink * (w @ pts)
    return pts, com
