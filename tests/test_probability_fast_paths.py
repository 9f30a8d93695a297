"""The probability block's quick paths (issue 14's speed target) against the general forms
they stand in for: equal bit for bit, since every part document must stay byte-identical."""
import math

import numpy as np
import pytest

from analyzer.wobble import _TURN_QUICK, TWO_PI, _turn


def _bits(a):
    return np.asarray(a, dtype=np.float64).view(np.int64)


@pytest.mark.parametrize("seed", range(4))
def test_turn_is_numpys_mod(seed):
    """Around every place the quick path changes rule (0, +-2 pi, 4 pi, -2 pi), far off
    them, and the wrap of differences of angles in [0, 2 pi] (the landing's arcs)."""
    rng = np.random.default_rng(seed)
    edges = [0.0, -0.0, TWO_PI, -TWO_PI, 2 * TWO_PI, -2 * TWO_PI, math.pi, -math.pi, 5e-324, -5e-324]
    near = np.concatenate([e + rng.uniform(-1e-12, 1e-12, 2000) for e in edges]
                          + [[np.nextafter(e, s) for e in edges for s in (-np.inf, np.inf)]])
    x = np.concatenate([near, edges, rng.uniform(-5 * TWO_PI, 5 * TWO_PI, 20_000), [1e300, -1e300, np.inf, -np.inf]])
    rng.shuffle(x)
    angles = np.mod(rng.uniform(-TWO_PI, 2 * TWO_PI, 300), TWO_PI)
    angles[:3] = [0.0, TWO_PI, np.nextafter(TWO_PI, 0)]
    diffs = (angles[:, None] - angles[None, :]).ravel()
    for v in (x, diffs, x[: _TURN_QUICK - 1], x[:_TURN_QUICK]):
        with np.errstate(invalid="ignore"):  # (the infinities)
            want, got = np.mod(v, TWO_PI), _turn(v)
        assert np.array_equal(_bits(got), _bits(want))
