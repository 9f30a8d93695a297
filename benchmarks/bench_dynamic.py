"""Dynamic model benchmark, printed as a table (never asserted): seconds of
``analyze_part(..., PlanParams(model="dynamic"))`` against the physical model's on the same
part, with the hull faces, resting faces and actions of each, and the part of the dynamic
time spent on its probabilities (``probability.DynamicWobbling``: the drop model, the
kernels at the candidate tilts, the tilt choice, the chains, the expected wobbles the
belief search ranks equally short strategies by; timed inside the same call) with its
ratio to the rest (issue 14's target: at most 0.5).

Parts: the demo catalog's tetrahedron, pebble, L-bracket and coin, and random polytopes
``random_polytope(default_rng(seed), n)`` of n = 12, 30, 100 points (seeds 1, 2, 3); with
--cad, the filleted CAD parts of tests/meshes (round.stl, plate_holes.STL, idler_riser.STL,
and busted.STL with --big), where the dynamic sweep meets long chains of tips.

Usage: python benchmarks/bench_dynamic.py [--big] [--cad]   (--big adds a 400-point polytope)
"""
from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from analyzer import PlanParams, analyze_part, probability
from analyzer.shapes import Coin, random_polytope

ROOT = Path(__file__).resolve().parent.parent


ODDS = [0.0]  # CPU seconds inside DynamicWobbling during the last timed call


def _timing(fn):
    def run(*args, **kwargs):
        start = time.process_time()
        try:
            return fn(*args, **kwargs)
        finally:
            ODDS[0] += time.process_time() - start
    return run


probability.DynamicWobbling.__init__ = _timing(probability.DynamicWobbling.__init__)
probability.DynamicWobbling.probabilities = _timing(probability.DynamicWobbling.probabilities)
# The tilt choice, and the expected wobbles the belief search ranks equal strategies by.
probability.DynamicWobbling.tilts = _timing(probability.Wobbling.tilts)
probability.DynamicWobbling.expected_wobbles = _timing(probability.Wobbling.expected_wobbles)


def timed(src, com, model):
    ODDS[0] = 0.0
    start = time.process_time()
    plan = analyze_part(src, com=com, params=PlanParams(model=model))
    return plan, time.process_time() - start


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--big", action="store_true")
    ap.add_argument("--cad", action="store_true")
    args = ap.parse_args()
    coin = Coin()
    parts = [(name, ROOT / "catalogs" / "demo" / f"{name}.stl", None)
             for name in ("misc/tetrahedron", "misc/pebble", "brackets/l_bracket")]
    parts.append(("coin", coin.mesh(), coin.com))
    sizes = [(1, 12), (2, 30), (3, 100)] + ([(4, 400)] if args.big else [])
    parts += [(f"polytope {n} (seed {seed})", random_polytope(np.random.default_rng(seed), n), None) for seed, n in sizes]
    if args.cad:
        names = ["round.stl", "plate_holes.STL", "idler_riser.STL"] + (["busted.STL"] if args.big else [])
        parts += [(name, ROOT / "tests" / "meshes" / name, None) for name in names]
    print(f"{'part':<26} {'faces':>5} {'resting':>7} {'actions':>7} {'physical s':>10} {'dynamic s':>9} {'ratio':>7}"
          f" {'odds s':>7} {'odds/rest':>9}")
    for name, src, com in parts:
        phys, t_phys = timed(src, com, "physical")
        dyn, t_dyn = timed(src, com, "dynamic")
        odds = ODDS[0]
        print(f"{name:<26} {dyn.faces.n:>5} {int(dyn.hierarchy.resting.sum()):>7} {dyn.spectrum.m:>7} "
              f"{t_phys:>10.3f} {t_dyn:>9.2f} {t_dyn / max(t_phys, 1e-9):>7.0f} {odds:>7.3f} "
              f"{odds / max(t_dyn - odds, 1e-9):>9.2f}", flush=True)


if __name__ == "__main__":
    main()
