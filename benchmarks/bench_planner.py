"""Planner benchmarks of issue 5, printed as tables (never asserted; see docs/performance.md).

1. Scaling: seconds per stage after the hull (faces, angles, spectrum, classes,
   strategies) for random convex polytopes and tessellated shapes at n ~ 50 .. 4000 hull
   faces, and the growth exponent fitted between n = 250 and n = 4000.
2. The hard case for the exact search: a near-sphere of ~500 hull faces, ~250 resting.
3. Files: generated ones of 10k-200k triangles, two hull-heavy ones with few triangles
   (a 1,280-face sphere, a 2,000-face polytope) and every mesh of tests/meshes:
   analyze_part(path) against trimesh.load + convex_hull (the floor, timed in turn with it)
   and against trimesh.load + trimesh.poses.compute_stable_poses (the peer, in a subprocess
   under a time cap, timed in turn with analyze_part there), plus what writing the JSON
   document costs.
4. Scale (issue 11.15): a 37,000-face hull, icosphere(7) and a 2-million-triangle capsule,
   each planned in its own process: wall and CPU seconds, peak memory (the process's
   maximum resident set) and the size of its JSON document.

Sections 1-3 give CPU seconds (process time), the best of a few runs, so that other jobs
on a shared machine inflate them less than wall time; section 4 gives both.

Usage (from the checkout):
    python benchmarks/bench_planner.py [--quick] [--only 1,2,3,4]
"""
from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import trimesh

from analyzer import PlanParams, analyze_part
from analyzer.angles import transition_angles
from analyzer.classes import class_hierarchy
from analyzer.hull import hull_faces, merge_facets, qhull
from analyzer.serialize import dumps, plan_to_dict
from analyzer.shapes import random_polytope
from analyzer.spectrum import angle_spectrum
from analyzer.strategy import Planner

SIZES = (50, 100, 250, 500, 1000, 2000, 4000)
SHARED = Path(__file__).resolve().parent.parent / "tests" / "meshes"
PARAMS = PlanParams()


def best_of(repeat: int, fn):
    """(best CPU seconds of this process, last result) of ``repeat`` calls: CPU time, so
    that other jobs on a shared machine inflate the figures less than wall time."""
    best, out = float("inf"), None
    for _ in range(repeat):
        t = time.process_time()
        out = fn()
        best = min(best, time.process_time() - t)
    return best, out


# ------------------------------------------------------------------ shapes by hull size
def fibonacci_sphere(count: int) -> np.ndarray:
    i = np.arange(count) + 0.5
    phi = np.arccos(1 - 2 * i / count)
    theta = np.pi * (1 + 5 ** 0.5) * i
    return np.c_[np.cos(theta) * np.sin(phi), np.sin(theta) * np.sin(phi), np.cos(phi)]


def rounded_box(k: int) -> np.ndarray:
    """A box 2 x 1.4 x 1 with filleted edges and corners: the hull of eight corner spheres
    (radius 0.2) sampled with about k points each."""
    s = fibonacci_sphere(8 * k) * 0.2
    half = np.array([1.0, 0.7, 0.5]) - 0.2
    return np.vstack([s[np.all(np.sign(s) == sign, axis=1)] + sign * half
                      for sign in np.array(np.meshgrid([-1, 1], [-1, 1], [-1, 1])).T.reshape(-1, 3)])


FAMILIES = {
    # name: (points for size parameter p, com, p for about n faces)
    "random polytope": (lambda p: random_polytope(np.random.default_rng(p), p), (0.02, -0.03, 0.01), lambda n: n // 2 + 2),
    "near-sphere": (lambda p: fibonacci_sphere(p), (0.01, 0.02, -0.1), lambda n: n // 2 + 2),
    "cylinder": (lambda p: trimesh.creation.cylinder(radius=1.0, height=1.5, sections=p).vertices,
                 (0.05, 0.0, -0.2), lambda n: max(n - 2, 3)),
    "capsule": (lambda p: trimesh.creation.capsule(height=1.0, radius=0.5, count=[p, p]).vertices,
                (0.0, 0.03, -0.1), lambda n: max(int(np.sqrt(n)), 4)),
    "filleted box": (rounded_box, (0.1, 0.05, -0.1), lambda n: max(n // 6, 4)),
}


def shape_with_faces(family: str, n: int):
    """Points whose hull has about n faces (one proportional correction of the guess)."""
    make, com, guess = FAMILIES[family]
    p = guess(n)
    got = hull_faces(make(p)).n
    if family == "capsule":
        p = max(int(round(p * np.sqrt(n / got))), 4)
    else:
        p = max(int(round(p * n / got)), 4)
    return make(p), np.asarray(com)


def stages(points, com, repeat: int) -> dict:
    """Seconds per stage, as analyze_part runs them (hull = qhull alone)."""
    t_hull, hull = best_of(repeat, lambda: qhull(points, PARAMS.coplanar_tol_deg, PARAMS.merge_tol))
    t_faces, faces = best_of(repeat, lambda: merge_facets(*hull))
    t_angles, trans = best_of(repeat, lambda: transition_angles(faces, com, PARAMS.model, PARAMS.stable_tol))
    t_spec, spec = best_of(repeat, lambda: angle_spectrum(trans.angle, np.radians(PARAMS.angle_tol_deg)))
    t_cls, hier = best_of(repeat, lambda: class_hierarchy(faces.n, trans, spec))

    def strategies():
        planner = Planner(hier, spec, PARAMS.budget)
        return [planner.shortest(planner.resting, o) for o in planner.minimal_outcomes(planner.resting)]

    t_strat, found = best_of(repeat, strategies)
    row = {"n": faces.n, "m": spec.m, "resting": int(hier.resting.sum()), "hull": t_hull,
           "faces": t_faces, "angles": t_angles, "spectrum": t_spec,
           "classes": t_cls, "strategies": t_strat,
           "exact": all(s is None or s.exact for s in found)}
    row["planning"] = sum(row[k] for k in ("faces", "angles", "spectrum", "classes", "strategies"))
    return row


def exponent(rows, lo=250, hi=4000) -> float:
    sel = [r for r in rows if lo * 0.8 <= r["n"] <= hi * 1.2]
    if len(sel) < 2:
        return float("nan")
    x = np.log([r["n"] for r in sel])
    y = np.log([r["planning"] for r in sel])
    return float(np.polyfit(x, y, 1)[0])


def scaling(families, sizes, repeat: int) -> dict:
    print("\n## 1. Scaling: seconds per stage after the hull (best of %d)" % repeat)
    head = f"{'shape':16s} {'n':>5s} {'m':>5s} {'rest':>5s} {'qhull':>7s} {'faces':>7s} {'angles':>7s} " \
           f"{'spectr':>7s} {'classes':>7s} {'strat':>7s} {'PLAN':>7s} exact"
    print(head)
    fits = {}
    for fam in families:
        rows = []
        for n in sizes:
            pts, com = shape_with_faces(fam, n)
            r = stages(pts, com, repeat)
            rows.append(r)
            print(f"{fam:16s} {r['n']:5d} {r['m']:5d} {r['resting']:5d} {r['hull']:7.4f} {r['faces']:7.4f} "
                  f"{r['angles']:7.4f} {r['spectrum']:7.4f} {r['classes']:7.4f} {r['strategies']:7.4f} "
                  f"{r['planning']:7.4f} {r['exact']}", flush=True)
        fits[fam] = rows
    print("\ntarget: planning 2000 hull faces < 1 s; growth exponent (n = 250..4000) <= 1.3")
    print(f"{'shape':16s} {'n~2000 s':>9s} {'met':>4s} {'exponent':>9s} {'met':>4s}")
    for fam, rows in fits.items():
        near = min(rows, key=lambda r: abs(r["n"] - 2000))
        e = exponent(rows)
        reached = abs(near["n"] - 2000) <= 300  # merging caps some families (cylinder)
        print(f"{fam:16s} {near['planning']:9.4f} {yes(near['planning'] < 1.0) if reached else '-':>4s} "
              f"{e:9.2f} {yes(e <= 1.3):>4s}")
    return fits


def yes(flag: bool) -> str:
    return "yes" if flag else "NO"


# ------------------------------------------------------------------ the hard search case
def hard_case(cap: float) -> None:
    print("\n## 2. Hard case: near-sphere, every minimal outcome and orientable face")
    pts, com = fibonacci_sphere(252), np.array([0.0, 0.0, -0.115])
    t, plan = best_of(1, lambda: analyze_part(pts, com=com))
    rest = int(plan.hierarchy.resting.sum())
    exact = all(s.exact for s in plan.outcomes)
    print(f"n={plan.faces.n} resting={rest} angles={plan.spectrum.m} outcomes={len(plan.outcomes)} "
          f"orientable={len(plan.orientable)} all exact={exact} seconds={t:.3f}")
    print(f"target: exact in < 10 s, else marked inexact: {yes(exact and t < 10 or not exact)}")
    # From a given subset of resting faces the search must rise first (strategy.py).
    code = ("import sys,time,numpy as np; sys.path.insert(0, %r); from bench_planner import fibonacci_sphere;"
            "from analyzer import analyze_part; pts=fibonacci_sphere(252); com=np.array([0,0,-0.115]);"
            "p=analyze_part(pts, com=com); r=np.flatnonzero(p.hierarchy.resting);"
            "init=np.random.default_rng(0).choice(r, 20, replace=False); t=time.process_time();"
            "q=analyze_part(pts, com=com, initial=init); print(time.process_time()-t, len(q.outcomes),"
            "all(s.exact for s in q.outcomes), max((len(s) for s in q.outcomes), default=0))"
            % str(Path(__file__).resolve().parent))
    out = run_capped(code, cap)
    if out is None:
        print(f"from 20 given resting faces: did not finish within {cap:.0f} s")
    else:
        secs, n_out, ex, longest = out.split()
        print(f"from 20 given resting faces: {float(secs):.2f} s, {n_out} outcomes, exact={ex}, longest={longest}")


#: One BLAS thread in the peer's process, as analyze_part uses: an idle BLAS thread spins for a
#: while after the peer's matrix products, and its CPU time fell on the next analyze_part timed
#: (angle_block: 23 ms there against 13 ms with one thread).
ONE_THREAD = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


def run_capped(code: str, cap: float, env: dict | None = None) -> str | None:
    """stdout of ``python -c code`` (``env``: variables added to the environment), or None
    past ``cap`` seconds."""
    try:
        done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=cap,
                              env=None if env is None else {**os.environ, **env})
    except subprocess.TimeoutExpired:
        return None
    if done.returncode:
        return "error: " + done.stderr.strip().splitlines()[-1]
    return done.stdout.strip()


# ------------------------------------------------------------------ files vs floor and peer
def hull_heavy_meshes(folder: Path) -> list[Path]:
    """Binary STL files whose hull is most of the mesh: a 1,280-face icosphere and the hull
    of a 1,002-point random polytope (about 2,000 faces)."""
    sphere, poly = folder / "sphere_1280.stl", folder / "polytope_2000.stl"
    trimesh.creation.icosphere(3).export(sphere)
    trimesh.Trimesh(random_polytope(np.random.default_rng(0), 1002)).convex_hull.export(poly)
    return [sphere, poly]


def generated_meshes(folder: Path, quick: bool) -> list[Path]:
    """Binary STL files of 10k-200k triangles: planar subdivision keeps the hull small, as
    in CAD exports whose triangles serve flat faces and fillets."""
    sub = lambda mesh, times: trimesh.Trimesh(*trimesh.remesh.subdivide(mesh.vertices, mesh.faces)) \
        if times == 1 else sub(trimesh.Trimesh(*trimesh.remesh.subdivide(mesh.vertices, mesh.faces)), times - 1)
    box = trimesh.convex.convex_hull(rounded_box(60))
    specs = [
        ("icosphere_20k", sub(trimesh.creation.icosphere(3), 2)),
        ("cylinder_65k", sub(trimesh.creation.cylinder(radius=1, height=2, sections=256), 3)),
        ("tube_100k", sub(trimesh.creation.annulus(r_min=0.6, r_max=1.0, height=2, sections=200), 3)),
        ("icosphere_82k", sub(trimesh.creation.icosphere(3), 3)),
        ("filleted_box_%dk" % (len(box.faces) * 16 // 1000), sub(box, 2)),
        ("capsule_185k", sub(trimesh.creation.capsule(height=1, radius=0.5, count=[38, 38]), 3)),
    ]
    if quick:
        specs = specs[:3]
    paths = []
    for name, mesh in specs:
        path = folder / f"{name}.stl"
        mesh.export(path)
        paths.append(path)
    return paths


#: ``analyze_part(path)`` and the peer in one process, in turn (the best of each): a ratio of
#: CPU times taken minutes apart on a shared machine moved by half between runs.
PEER = """
import sys, time, warnings, trimesh
warnings.filterwarnings("ignore")
sys.path.insert(0, {here!r})
from analyzer import analyze_part
path, ours, peer = {path!r}, 1e9, 1e9
for _ in range({runs}):
    t = time.process_time(); analyze_part(path); ours = min(ours, time.process_time() - t)
    t = time.process_time(); trimesh.poses.compute_stable_poses(trimesh.load(path, force="mesh"))
    peer = min(peer, time.process_time() - t)
print(ours, peer)
"""


def in_turn(runs: int, *fns) -> list:
    """The best CPU seconds of each of ``fns``, called in turn ``runs`` times (so that a
    slower spell of a shared machine falls on all of them), and the last results."""
    best, out = [float("inf")] * len(fns), [None] * len(fns)
    for _ in range(runs):
        for i, fn in enumerate(fns):
            t = time.process_time()
            out[i] = fn()
            best[i] = min(best[i], time.process_time() - t)
    return best + out



def files(paths, repeat: int, cap: float, hull_heavy=()) -> None:
    print("\n## 3. Files: analyze_part(path) vs trimesh.load + convex_hull (floor) and vs load + "
          f"compute_stable_poses (peer, cap {cap:.0f} s); CPU seconds, best of {repeat} (small files more)")
    print(f"{'file':24s} {'tri':>7s} {'n':>5s} {'floor s':>8s} {'ours s':>8s} {'ratio':>6s} {'<=2':>4s} "
          f"{'peer s':>8s} {'ours s':>8s} {'faster':>6s} {'json s':>7s} {'json MB':>7s}")
    for path in paths:
        tri = len(trimesh.load(str(path), force="mesh").faces)
        runs = max(repeat, 15) if tri < 50_000 else repeat  # small files are cheap to repeat
        try:
            trimesh.load(str(path), force="mesh").convex_hull
        except Exception as exc:  # e.g. a file trimesh reads as an empty scene
            print(f"{path.name:24s} {tri:7d} trimesh.load + convex_hull failed: {type(exc).__name__}: {exc}")
            continue
        try:
            floor, ours, _, plan = in_turn(runs, lambda: trimesh.load(str(path), force="mesh").convex_hull,
                                           lambda: analyze_part(path))
        except Exception as exc:  # a bad shared mesh is reported, not fatal
            print(f"{path.name:24s} {tri:7d} analysis failed: {type(exc).__name__}: {exc}")
            continue
        t_json, text = best_of(1, lambda: dumps(plan_to_dict(plan, part=path.stem)))
        here = str(Path(__file__).resolve().parent.parent)
        out = run_capped(PEER.format(here=here, path=str(path), runs=min(runs, 5)), cap, ONE_THREAD)
        if out is None:
            peer_s, there, faster = f"DNF>{cap:.0f}", "-", "yes"
        elif out.startswith("error"):
            peer_s, there, faster = "error", "-", "-"
        else:  # (the ratio of the two measured in turn in that process)
            mine, peer = (float(x) for x in out.split())
            peer_s, there, faster = f"{peer:8.4f}", f"{mine:8.4f}", f"{peer / mine:5.2f}x" if mine < peer else "NO"
        ratio = ours / floor
        in_range = 10_000 <= tri <= 200_000 or path in hull_heavy
        print(f"{path.name:24s} {tri:7d} {plan.faces.n:5d} {floor:8.4f} {ours:8.4f} {ratio:6.2f} "
              f"{yes(ratio <= 2.0) if in_range else '-':>4s} {peer_s:>8s} {there:>8s} {faster:>6s} {t_json:7.3f} "
              f"{len(text) / 1e6:7.2f}", flush=True)
    print("ratio target (<= 2.0) applies to 10k-200k triangles and the two hull-heavy files; the floor and "
          "ours are timed in turn; the peer and the second 'ours s' are timed in turn in the peer's process, "
          "one BLAS thread; 'faster' = how many times analyze_part is below the peer there")


SCALE = {
    # name: (code making ``pts`` or writing ``path``, centre of mass or None)
    "near-sphere, 36,666 hull faces": ("pts = fibonacci_sphere(18500)", (0.01, 0.02, -0.1)),
    "icosphere(7) STL, 327,680 triangles": ("path = tmp + '/ico7.stl'; trimesh.creation.icosphere(7).export(path)", None),
    "capsule STL, 1,996,000 triangles": (
        "path = tmp + '/capsule.stl'; trimesh.creation.capsule(height=1.0, radius=0.5, count=[1000, 1000]).export(path)",
        None),
}
SCALE_CHILD = """
import json, resource, sys, tempfile, time, numpy as np, trimesh
sys.path.insert(0, {here!r})
from bench_planner import fibonacci_sphere
from analyzer import analyze_part
from analyzer.serialize import dumps, plan_to_dict
tmp = tempfile.mkdtemp(); pts = path = None
{make}
wall, cpu = time.perf_counter(), time.process_time()
plan = analyze_part(path if path else pts, com={com!r})
wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
t = time.perf_counter(); text = dumps(plan_to_dict(plan)); t_json = time.perf_counter() - t
print(json.dumps(dict(n=plan.faces.n, m=plan.spectrum.m, tri=plan.n_triangles, wall=wall, cpu=cpu, peak=peak,
                      json_s=t_json, json_mb=len(text.encode()) / 1e6,
                      peak_all=resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024)))
"""


def scale(cap: float) -> None:
    print("\n## 4. Scale: each part planned in its own process (peak = maximum resident set of that process)")
    print(f"{'part':38s} {'faces':>7s} {'levels':>6s} {'wall s':>7s} {'CPU s':>7s} {'peak GiB':>8s} "
          f"{'JSON MB':>7s} {'JSON s':>6s} {'peak w/ JSON':>12s}")
    from analyzer.catalog import DEFAULT_MEMORY_LIMIT_MB
    for name, (make, com) in SCALE.items():
        code = SCALE_CHILD.format(here=str(Path(__file__).resolve().parent), make=make, com=com)
        out = run_capped(code, cap)
        if out is None or out.startswith("error"):
            print(f"{name:38s} {out or f'did not finish within {cap:.0f} s'}")
            continue
        r = json.loads(out.splitlines()[-1])
        print(f"{name:38s} {r['n']:7d} {r['m']:6d} {r['wall']:7.2f} {r['cpu']:7.2f} {r['peak'] / 2**30:8.2f} "
              f"{r['json_mb']:7.2f} {r['json_s']:6.2f} {r['peak_all'] / 2**30:12.2f}", flush=True)
    print(f"targets: the 37,000-face hull in < 5 s, < 0.5 GB, JSON < 10 MB; the others within the default "
          f"memory limit ({DEFAULT_MEMORY_LIMIT_MB:.0f} MiB)")


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer shapes, sizes and repeats (a few minutes)")
    ap.add_argument("--only", default="1,2,3,4", help="sections to run, e.g. 3,4 (default all)")
    args = ap.parse_args(argv)
    quick = args.quick
    only = {int(x) for x in args.only.split(",")}
    print(f"# bench_planner {datetime.datetime.now(datetime.timezone.utc).isoformat(timespec='seconds')}")
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
          f"Python {platform.python_version()}, numpy {np.__version__}, trimesh {trimesh.__version__}")
    print(f"command: {' '.join([Path(sys.executable).name] + sys.argv)}")
    families = ["random polytope", "near-sphere", "cylinder"] if quick else list(FAMILIES)
    sizes = (250, 1000, 2000, 4000) if quick else SIZES
    if 1 in only:
        scaling(families, sizes, 1 if quick else 3)
    if 2 in only:
        hard_case(30.0 if quick else 120.0)
    if 3 in only:
        with tempfile.TemporaryDirectory() as tmp:
            heavy = hull_heavy_meshes(Path(tmp))
            paths = heavy + generated_meshes(Path(tmp), quick)
            paths += sorted(p for p in SHARED.iterdir() if p.suffix.lower() in (".stl", ".obj")
                            and p.stat().st_size > 0)
            files(paths, 1 if quick else 3, 30.0 if quick else 120.0, hull_heavy=heavy)
    if 4 in only:
        scale(600.0)


if __name__ == "__main__":
    main()
