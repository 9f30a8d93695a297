"""Write the per-part JSON documents of a fixed set of parts, to check that a change to the
code leaves every document byte-identical (a speed-up must not change a result).

    python scripts/document_digests.py OUT_DIR [--quick]
    cmp -s / diff -r BEFORE_DIR AFTER_DIR    # or compare OUT_DIR/digests.txt

The parts: every mesh of tests/meshes (default settings, and the paper model with a target
and given initial faces on a few), every part of the demo catalog (as ``analyzer run`` plans
it: its manifest's settings, feeder and overrides) and generated shapes (the benchmark's
hull-heavy files, near-spheres, random polytopes, a cylinder, a capsule, the coin, with given
centres of mass), and a few of them under the dynamic model.  Each document is ``serialize.dumps(plan_to_dict(plan))``, advice included.
"""
from __future__ import annotations

import argparse
import hashlib
import sys
import tempfile
from pathlib import Path

import numpy as np
import trimesh

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "benchmarks"))

from analyzer import PlanParams, analyze_part  # noqa: E402
from analyzer.catalog import load_catalog  # noqa: E402
from analyzer.errors import AnalyzerError  # noqa: E402
from analyzer.pipeline import _task, analyze_task  # noqa: E402
from analyzer.serialize import dumps, plan_to_dict  # noqa: E402
from analyzer.shapes import Coin, random_polytope  # noqa: E402
from bench_planner import fibonacci_sphere, generated_meshes, hull_heavy_meshes, rounded_box  # noqa: E402


def documents(quick: bool, tmp: Path):
    """(name, document text) of every part."""
    meshes = sorted(p for p in (ROOT / "tests" / "meshes").iterdir()
                    if p.suffix.lower() in (".stl", ".obj") and p.stat().st_size > 0)
    for path in meshes:
        yield f"meshes/{path.name}", _doc(path)
    for name in ("featuretype.STL", "plate_holes.STL", "round.stl", "fuze.obj"):
        path = ROOT / "tests" / "meshes" / name
        plan = analyze_part(path)
        resting = np.flatnonzero(plan.hierarchy.resting)
        yield f"meshes/{name}-paper-target", _doc(path, params=PlanParams(model="paper"),
                                                  initial=resting[: max(2, len(resting) // 2)].tolist(),
                                                  target=str(int(resting[-1])))
    for name in ("featuretype.STL", "round.stl"):  # the dynamic model, its kernel included
        yield f"meshes/{name}-dynamic", _doc(ROOT / "tests" / "meshes" / name, params=PlanParams(model="dynamic"))
    catalog = load_catalog(ROOT / "catalogs" / "demo")
    for spec in catalog.parts:
        if spec.error:
            continue
        task = _task(catalog, spec, "", (), 5_000_000)
        task["file"] = str(catalog.root / spec.file)
        yield f"demo/{spec.id}", dumps(analyze_task(task))
    for path in hull_heavy_meshes(tmp) + ([] if quick else generated_meshes(tmp, quick=False)):
        yield f"generated/{path.name}", _doc(path)
    shapes = {
        "near-sphere-252": (fibonacci_sphere(252), (0.0, 0.0, -0.115)),
        "near-sphere-1000": (fibonacci_sphere(1000), (0.01, 0.02, -0.1)),
        "filleted-box-40": (rounded_box(40), (0.1, 0.05, -0.1)),
        "cylinder-64": (trimesh.creation.cylinder(radius=1.0, height=1.5, sections=64).vertices, (0.05, 0.0, -0.2)),
        "capsule-20": (trimesh.creation.capsule(height=1.0, radius=0.5, count=[20, 20]).vertices, (0.0, 0.03, -0.1)),
        "coin": (Coin().mesh().vertices, Coin().com),
        "coin-centred": (Coin().mesh().vertices, (0.0, 0.0, 0.0)),
    }
    for seed, n in ((1, 12), (2, 40), (3, 150), (4, 600)):
        shapes[f"polytope-{n}-seed{seed}"] = (random_polytope(np.random.default_rng(seed), n), (0.02, -0.03, 0.01))
    for name, (points, com) in shapes.items():
        yield f"shapes/{name}", _doc(points, com=com)
        if not quick and name in ("coin", "polytope-40-seed2", "near-sphere-252"):
            yield f"shapes/{name}-paper", _doc(points, com=com, params=PlanParams(model="paper"))
        if not quick and name in ("coin", "polytope-12-seed1"):
            yield f"shapes/{name}-dynamic", _doc(points, com=com, params=PlanParams(model="dynamic"))


def _doc(part, **kwargs) -> str:
    """The document, or the one-line error a part that cannot be planned gets (also a result)."""
    try:
        return dumps(plan_to_dict(analyze_part(part, **kwargs)))
    except (AnalyzerError, ValueError) as exc:
        return f"error: {exc}"


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", type=Path)
    ap.add_argument("--quick", action="store_true", help="without the large generated files")
    args = ap.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    lines = []
    with tempfile.TemporaryDirectory() as tmp:
        for name, text in documents(args.quick, Path(tmp)):
            data = text.encode("utf-8")
            file = args.out / (name.replace("/", "__") + ".json")
            file.write_bytes(data)
            lines.append(f"{hashlib.sha256(data).hexdigest()}  {name}")
            print(lines[-1], flush=True)
    (args.out / "digests.txt").write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
