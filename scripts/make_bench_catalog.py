"""Generate the catalog-throughput benchmark catalog (issue 5, item 3): N parts of mixed
shapes, median about 100 hull faces, as small binary STL files plus a catalog.toml.

    python scripts/make_bench_catalog.py OUT_DIR [--parts 1000] [--seed 5]

The same seed and part count give byte-identical files.  Families (share of the parts):
boxes, wedges, prisms, the paper's coins (with their centre-of-mass override), tessellated
cylinders, UV spheres and icospheres stretched into near-spheres, random convex polytopes,
and extruded non-convex profiles (L, T, cross, gear).  Every part gets a random size in
millimetres and a random rigid placement, so no two are alike and none is axis-aligned.
Keep OUT_DIR out of git (e.g. under /tmp).
"""
from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import trimesh

from analyzer.shapes import Coin, box, convex_mesh, extrude, prism, random_polytope, wedge


def _box(rng):
    return box(*rng.uniform(5, 60, size=3))


def _wedge(rng):
    return wedge(*rng.uniform(5, 50, size=3))


def _prism(rng):
    return prism(int(rng.integers(3, 13)), rng.uniform(5, 30), rng.uniform(3, 60))


def _cylinder(rng):
    # Turned parts: every curved surface a fan of facets (the common CAD export).
    return prism(int(rng.integers(48, 240)), rng.uniform(3, 30), rng.uniform(2, 80))


def _uv_sphere(rng):
    m = trimesh.creation.uv_sphere(radius=1.0, count=[int(rng.integers(6, 13)), int(rng.integers(8, 17))])
    m.apply_scale(rng.uniform(5, 25) * rng.uniform(0.8, 1.25, size=3))  # a near-sphere, not a ball
    return m


def _icosphere(rng):
    m = trimesh.creation.icosphere(subdivisions=int(rng.integers(1, 3)), radius=1.0)
    m.apply_scale(rng.uniform(5, 25) * rng.uniform(0.8, 1.25, size=3))
    return m


def _polytope(rng):
    return convex_mesh(random_polytope(rng, int(rng.integers(24, 110))) * rng.uniform(5, 30))


def _l_profile(rng):
    w, h = rng.uniform(10, 50, size=2)
    t = rng.uniform(0.1, 0.35) * min(w, h)
    return extrude([(0, 0), (w, 0), (w, t), (t, t), (t, h), (0, h)], rng.uniform(3, 40), kernel=(t / 2, t / 2))


def _t_profile(rng):
    w, h = rng.uniform(10, 50, size=2)
    s, t = rng.uniform(0.1, 0.3) * w, rng.uniform(0.1, 0.3) * h
    pts = [(-s / 2, 0), (s / 2, 0), (s / 2, h - t), (w / 2, h - t), (w / 2, h), (-w / 2, h), (-w / 2, h - t),
           (-s / 2, h - t)]
    return extrude(pts, rng.uniform(3, 40), kernel=(0, h - t / 2))


def _cross(rng):
    a, b = rng.uniform(10, 40), rng.uniform(2, 8)
    pts = [(b, -b), (a, -b), (a, b), (b, b), (b, a), (-b, a), (-b, b), (-a, b), (-a, -b), (-b, -b), (-b, -a),
           (b, -a)]
    return extrude(pts, rng.uniform(2, 20), kernel=(0, 0))


def _gear(rng):
    teeth = int(rng.integers(12, 64))
    r_out = rng.uniform(10, 40)
    r_in = r_out * rng.uniform(0.8, 0.92)
    t = 2 * np.pi * np.arange(4 * teeth) / (4 * teeth)
    r = np.where(np.arange(4 * teeth) % 4 < 2, r_out, r_in)
    return extrude(np.c_[r * np.cos(t), r * np.sin(t)], rng.uniform(2, 20), kernel=(0, 0))


#: (folder, builder, weight): weights chosen so the median part has about 100 hull faces.
FAMILIES = (
    ("boxes", _box, 6), ("wedges", _wedge, 4), ("prisms", _prism, 6), ("coins", None, 5),
    ("turned", _cylinder, 28), ("spheres", _uv_sphere, 10), ("spheres", _icosphere, 4),
    ("polytopes", _polytope, 25), ("profiles", _l_profile, 2), ("profiles", _t_profile, 2),
    ("profiles", _cross, 2), ("profiles", _gear, 6),
)


def _rigid(rng) -> np.ndarray:
    """A random rotation (uniform) and translation, as a 4x4 transform."""
    q = rng.normal(size=4)
    m = trimesh.transformations.quaternion_matrix(q / np.linalg.norm(q))
    m[:3, 3] = rng.uniform(-50, 50, size=3)
    return m


def generate(out: Path, parts: int, seed: int) -> list:
    """Write ``parts`` meshes and catalog.toml under ``out``; returns the file names."""
    rng = np.random.default_rng(seed)
    weights = np.array([f[2] for f in FAMILIES], dtype=float)
    picks = rng.choice(len(FAMILIES), size=parts, p=weights / weights.sum())
    entries, files = [], []
    for i, k in enumerate(picks):
        folder, build, _ = FAMILIES[k]
        part_rng = np.random.default_rng([seed, i])
        com = None
        if build is None:
            coin = Coin(n=int(part_rng.integers(8, 49)), a=1.0, h=part_rng.uniform(0.15, 0.45),
                        delta=part_rng.uniform(0.02, 0.1))
            mesh, com = coin.mesh(), np.array(coin.com)
            scale = part_rng.uniform(5, 20)
            mesh.apply_scale(scale)
            com = com * scale
        else:
            mesh = build(part_rng)
        placement = _rigid(part_rng)
        mesh.apply_transform(placement)
        rel = f"{folder}/part_{i:04d}.stl"
        path = out / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(trimesh.exchange.stl.export_stl(mesh))
        files.append(rel)
        if com is not None:
            c = trimesh.transform_points(com[None, :], placement)[0]
            entries.append(f'[[part]]\nfile = "{rel}"\ncom = [{c[0]:.9g}, {c[1]:.9g}, {c[2]:.9g}]\n')
    manifest = ("# Generated by scripts/make_bench_catalog.py (issue 5 catalog-throughput benchmark).\n"
                f"# parts = {parts}, seed = {seed}\n\n[defaults]\nunits = \"mm\"\ntime_limit_s = 120\n\n"
                + "\n".join(entries))
    (out / "catalog.toml").write_text(manifest, encoding="utf-8")
    return files


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", help="folder to write the catalog into (created; keep it out of git)")
    ap.add_argument("--parts", type=int, default=1000)
    ap.add_argument("--seed", type=int, default=5)
    args = ap.parse_args()
    out = Path(args.out)
    if out.exists() and any(out.iterdir()):
        raise SystemExit(f"{out} is not empty; choose a new folder (stale parts would join the catalog)")
    out.mkdir(parents=True, exist_ok=True)
    files = generate(out, args.parts, args.seed)
    size = sum((out / f).stat().st_size for f in files)
    print(f"{len(files)} parts, {size / 1e6:.1f} MB of STL in {out}")


if __name__ == "__main__":
    main()
