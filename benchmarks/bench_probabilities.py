"""What the probabilities (issue 14) add to ``analyze_part``, printed as a table (never
asserted): on bench_planner.py's generated files (10k-200k triangles) and tests/meshes, the
best of a few runs of analyze_part(path), the part of it spent in the probability block
(``probability.Wobbling``: building it, choosing the tilts, the odds; timed inside the same
runs, so both see the same machine load), and their ratio against the rest (the planner as
it was: the target is at most 0.5), with the block's own split (drop model, wobble kernels,
Markov chains, kernel check), and what the best yields' search (``yields.best_yields``, not
part of analyze_part: the tilts of every performable action and the search; the document
makes it for dynamic-model plans only) costs after it on the same plan, and then the search
within a fixed cycle (``yields.cycle_yields``: the candidate tilts' kernels not made yet,
their powers and the search; the document makes it after the best yields).  Times
are CPU seconds of this process.

    python benchmarks/bench_probabilities.py [--quick] [--repeat N]
"""
from __future__ import annotations

import argparse
import datetime
import os
import platform
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path

import numpy as np
import trimesh

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_planner import SHARED, generated_meshes  # noqa: E402

import analyzer.probability as probability  # noqa: E402
from analyzer import analyze_part, best_yields, cycle_yields  # noqa: E402

PARTS = ("drop", "kernel_of", "moves", "settling", "worst", "kernel_check")


class Timer:
    """Wraps the probability block and its parts to time them inside analyze_part."""

    def __init__(self):
        self.seconds = defaultdict(float)
        for name in ("__init__", "tilts", "probabilities"):
            self._wrap(probability.Wobbling, name, "block")
        for name in ("drop", "moves_at", "kernel_of", "kernel_check"):
            self._wrap(probability, name, name)
        self._wrap(probability.markov.Chain, "settling", "settling")
        self._wrap(probability.markov.Chain, "worst", "worst")

    def _wrap(self, module, name, label):
        inner = getattr(module, name)

        def timed(*args, **kwargs):
            t = time.process_time()
            try:
                return inner(*args, **kwargs)
            finally:
                self.seconds[label] += time.process_time() - t

        setattr(module, name, timed)


def measure(path: Path, repeat: int, timer: Timer) -> tuple:
    """(best total seconds, the block's seconds and split in that run, plan).  CPU seconds
    of this process (as bench_planner.py's): other jobs on a shared machine spread wall
    times 2-3x for the same code (measured 2026-12-24), CPU times far less."""
    best = None
    for _ in range(repeat):
        timer.seconds.clear()
        t = time.process_time()
        plan = analyze_part(path)
        total = time.process_time() - t
        if best is None or total < best[0]:
            best = (total, dict(timer.seconds), plan)
    return best


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="the first three generated files only")
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args(argv)
    print(f"# bench_probabilities {datetime.datetime.now(datetime.timezone.utc).isoformat(timespec='seconds')}")
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, load "
          f"{os.getloadavg()[0]:.1f}, Python {platform.python_version()}, numpy {np.__version__}")
    timer = Timer()
    head = (f"{'file':24s} {'tri':>7s} {'n':>5s} {'rest':>5s} {'total s':>8s} {'prob s':>7s} {'ratio':>6s} "
            f"{'<=0.5':>5s} | {'drop':>6s} {'moves':>6s} {'chains':>6s} {'check':>6s}  kernels | {'yields s':>8s} "
            f"{'cycle s':>7s}")
    with tempfile.TemporaryDirectory() as tmp:
        paths = generated_meshes(Path(tmp), args.quick)
        paths += sorted(p for p in SHARED.iterdir() if p.suffix.lower() in (".stl", ".obj") and p.stat().st_size > 0)
        print(head)
        ratios = []
        for path in paths:
            try:
                tri = len(trimesh.load(str(path), force="mesh").faces)
                analyze_part(path)  # warm caches and imports
                total, split, plan = measure(path, args.repeat, timer)
            except Exception as exc:  # a bad shared mesh is reported, not fatal
                print(f"{path.name:24s} failed: {type(exc).__name__}: {exc}")
                continue
            block = split.get("block", 0.0)
            ratio = block / max(total - block, 1e-9)
            ratios.append(ratio)
            chains = split.get("settling", 0.0) + split.get("worst", 0.0)
            kernels = len(plan.probabilities.tilts) if plan.probabilities else 0
            t = time.process_time()
            best_yields(plan, any_model=True)  # (the plan's own wobbles; the document searches dynamic plans only)
            search = time.process_time() - t
            t = time.process_time()
            cycle_yields(plan, any_model=True)  # (after the best yields, as the document makes them)
            cycle = time.process_time() - t
            print(f"{path.name:24s} {tri:7d} {plan.faces.n:5d} {int(plan.hierarchy.resting.sum()):5d} {total:8.4f} "
                  f"{block:7.4f} {ratio:6.2f} {'yes' if ratio <= 0.5 else 'NO':>5s} | {split.get('drop', 0):6.3f} "
                  f"{split.get('moves_at', 0):6.3f} {chains:6.3f} {split.get('kernel_check', 0):6.3f}  {kernels} actions"
                  f" | {search:8.4f} {cycle:7.4f}",
                  flush=True)
        print(f"\nratio = probability block / the rest of analyze_part; target <= 0.5; "
              f"median {np.median(ratios):.2f}, max {max(ratios):.2f}")


if __name__ == "__main__":
    main()
