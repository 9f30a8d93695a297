"""Command line: ``analyzer plan PART`` (one part), ``analyzer simulate PART`` (its plan
replayed in MuJoCo), ``analyzer run [CATALOG]`` (a catalog into a results folder) and
``analyzer report RESULTS_DIR`` (its HTML/PDF reports).

Exit codes: 0 done; 1 ``run --fail-on`` found what it was asked to fail on (the parts that
tripped it are named on stderr), or ``plan``'s declared target cannot be reached, even up to
the part's symmetry; 2 the command could not do its work (bad arguments or manifest, an empty
catalog, an unusable or locked results folder, a failed write, no Dask workers, reports
failed); 130 interrupted (SIGINT), 143 terminated (SIGTERM): the parts finished so far are kept.
"""
from __future__ import annotations

import argparse
import dataclasses
import math
import os
import signal
import sys
from pathlib import Path

from . import __version__
from .analyze import PlanParams, Target, analyze_part
from .backends import DASK_WAIT_S
from .errors import AnalyzerError
from .feeder import Feeder
from .margins import parse_com_tolerance
from .poses import PoseDeclaration
from .serialize import dumps, plan_to_dict
from .table_speed import MIN_RAMP_T0
from .text import plan_table


def _floats(n: int, what: str):
    """An argparse type: ``n`` comma-separated finite numbers."""
    def parse(text: str) -> tuple:
        try:
            vals = tuple(float(v) for v in text.split(","))
        except ValueError:
            vals = ()
        if len(vals) != n or not all(math.isfinite(v) for v in vals):
            raise argparse.ArgumentTypeError(f"{what} must be {n} comma-separated finite numbers, got {text!r}")
        return vals
    return parse


def _com(text: str) -> tuple:
    """--com: 3 numbers, or 2 for a planar profile (which one ``main`` checks once it knows)."""
    for n in (3, 2):
        try:
            return _floats(n, "--com")(text)
        except argparse.ArgumentTypeError:
            pass
    raise argparse.ArgumentTypeError(
        f"--com must be 3 comma-separated finite numbers (2 for a planar profile), got {text!r}")


def _face_ids(text: str) -> list:
    try:
        ids = [int(v) for v in text.split(",")]
    except ValueError:
        ids = []
    if not ids or min(ids) < 0:
        raise argparse.ArgumentTypeError(f"expected face ids like '0,2', got {text!r}")
    return ids


def _com_tolerance(text: str):
    try:
        return parse_com_tolerance(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def _face_groups(text: str) -> tuple:
    """Groups of face ids: '0,1;2,3'."""
    return tuple(tuple(_face_ids(group)) for group in text.split(";"))


def add_plan_options(p: argparse.ArgumentParser) -> None:
    """Planner options of ``plan`` and ``simulate`` (defaults from PlanParams); ``run`` reads
    them from catalog.toml (its ``--model`` overrides the model)."""
    d = PlanParams()
    p.add_argument("--model", choices=["physical", "paper", "dynamic"], default=d.model,
                   help="transition model: edge segment (physical, default), edge line (paper), "
                        "or tips that carry momentum across edges (dynamic)")
    p.add_argument("--restitution", type=float, default=d.restitution, metavar="E",
                   help=f"dynamic model: coefficient of restitution in [0, 1] (default {d.restitution:g})")
    p.add_argument("--coplanar-tol", type=float, default=d.coplanar_tol_deg, metavar="DEG",
                   help=f"merge adjacent hull facets closer than this angle (default {d.coplanar_tol_deg})")
    p.add_argument("--merge-tol", type=float, default=d.merge_tol, metavar="REL",
                   help=f"merge hull facets whose planes are this close, relative to the part size (default {d.merge_tol})")
    p.add_argument("--angle-tol", type=float, default=d.angle_tol_deg, metavar="DEG",
                   help=f"transition angles this close are one action (default {d.angle_tol_deg})")
    p.add_argument("--budget", type=int, default=d.budget,
                   help=f"search steps for the exact shortest strategies (default {d.budget})")
    p.add_argument("--symmetry-tol", type=float, default=d.symmetry_tol, metavar="REL",
                   help="a rotation moving every hull face this close to another's plane, relative to the part "
                        f"size, is a symmetry: its faces are one pose (default {d.symmetry_tol:g})")
    p.add_argument("--com-tolerance", type=_com_tolerance, default=d.com_tolerance, metavar="LEN|PCT",
                   help="how far the real centre of mass may lie from the nominal one: mesh units (0.2) or a "
                        f"percentage of the part's size (1%%); tilts are chosen for it, plans below it flagged "
                        f"(default {d.com_tolerance.replace('%', '%%')})")
    p.add_argument("--units", metavar="UNIT",
                   help="the unit of the mesh's coordinates (mm, cm, m, in, ...): the dynamic model then says in "
                        "seconds how slowly the table must tilt (default: not given)")


def add_feeder_options(p: argparse.ArgumentParser, defaults: str) -> None:
    """The feeder's limits, shared by ``plan`` and ``run`` (``defaults`` says where an
    option left out comes from)."""
    p.add_argument("--tilt-accuracy", type=float, metavar="DEG",
                   help=f"how precisely the table holds a tilt, degrees ({defaults})")
    p.add_argument("--max-tilt", type=float, metavar="DEG", help=f"the steepest tilt the table reaches ({defaults})")
    p.add_argument("--max-wobbles", type=int, metavar="N", help=f"the most wobbles the feeder may spend ({defaults})")
    p.add_argument("--wobble-s", type=float, metavar="S", help=f"seconds one wobble takes ({defaults})")
    p.add_argument("--settle-probability", type=float, metavar="Q",
                   help=f"how sure each step's repetitions make it that the part settled ({defaults})")
    p.add_argument("--max-repetitions", type=int, metavar="N",
                   help=f"the most wobbles a strategy may repeat before the part is flagged slow_to_settle ({defaults})")
    p.add_argument("--min-yield", type=float, metavar="P",
                   help=f"the least probability of ending on the recommended faces before low_yield ({defaults})")
    p.add_argument("--wobbles-per-step", type=int, metavar="N",
                   help=f"the wobbles a line with a fixed cycle gives every step: the best yields within it ({defaults})")


def feeder_from_args(args, base: Feeder) -> Feeder:
    """``base`` with the limits given on the command line."""
    given = {"tilt_accuracy_deg": args.tilt_accuracy, "max_tilt_deg": args.max_tilt, "max_wobbles": args.max_wobbles,
             "wobble_s": args.wobble_s, "settle_probability": args.settle_probability,
             "max_repetitions": args.max_repetitions, "min_yield": args.min_yield,
             "wobbles_per_step": args.wobbles_per_step}
    return Feeder(**{**base.as_dict(), **{k: v for k, v in given.items() if v is not None}})


def params_from_args(args) -> PlanParams:
    return PlanParams(model=args.model, restitution=args.restitution, coplanar_tol_deg=args.coplanar_tol, merge_tol=args.merge_tol,
                      angle_tol_deg=args.angle_tol, budget=args.budget, symmetry_tol=args.symmetry_tol,
                      com_tolerance=args.com_tolerance, units=args.units)


def cmd_plan(args) -> int:
    from .planar.part import is_drawing

    if args.polygon or args.section or is_drawing(args.part):  # a profile tilted left or right
        from .planar.command import plan_command
        return plan_command(args, params_from_args(args), feeder_from_args(args, Feeder()))
    if args.part is None:
        raise ValueError("give a part file (or --polygon 'x1,y1;x2,y2;...')")
    target = Target.parse(args.target, args.target_tol) if args.target else None
    declared = PoseDeclaration(same=args.same_poses or (), marked=args.marked_faces or (), distinct=args.distinct_faces)
    plan = analyze_part(args.part, com=args.com, params=params_from_args(args), initial=args.initial, target=target,
                        feeder=feeder_from_args(args, Feeder()), declared_poses=declared,
                        rigid_assembly=args.rigid_assembly)
    doc = plan_to_dict(plan, part=str(args.part), full_lists=True if args.full_lists else None)
    if args.json:
        sys.stdout.write(dumps(doc))
    else:
        sys.stdout.write(plan_table(plan, doc, str(args.part), verbose=args.verbose))
    unreachable = [f["reason"] for f in doc["flags"] if f["code"] == "target_unreachable"]
    if unreachable:
        print(f"analyzer: target_unreachable: {unreachable[0]}", file=sys.stderr)
        return 1
    return 0


#: Wobbles per step of a replay by default.
WOBBLES = 15
SIM_MISSING = "analyzer simulate needs MuJoCo, the optional 'sim' extra: pip install 'analyzer[sim]'"


def load_simulator():
    """``analyzer.simulate.run``, or a one-line error naming the extra when MuJoCo is
    missing (only the simulator needs it)."""
    try:
        from .simulate import run
    except ImportError as exc:
        if exc.name == "mujoco" or "mujoco" in str(exc):
            raise AnalyzerError(SIM_MISSING) from None
        raise
    return run


def cmd_simulate(args) -> int:
    from .meshio import load_mesh

    run = load_simulator()
    from .simulate.text import replay_text, scan_text

    if args.worst_start and args.pose is None:
        raise AnalyzerError("--worst-start replays a pose's best strategy for the worst start face: it needs --pose P")
    target = Target.parse(args.target, args.target_tol) if args.target else None
    mesh = load_mesh(args.part)
    plan = analyze_part(mesh, com=args.com, params=params_from_args(args), target=target,
                        feeder=feeder_from_args(args, Feeder()))
    schedule = repetitions = None
    if args.pose is not None:  # a pose's best-yield strategy instead of the recommended one
        if args.scan:
            raise AnalyzerError("--scan scans the recommended strategy's windows; it does not go with --pose")
        schedule, repetitions = (run.best_yield_schedule(plan, args.pose, worst_start=args.worst_start)
                                 if args.fixed_cycle is None
                                 else run.cycle_yield_schedule(plan, args.pose, args.fixed_cycle or None,
                                                               args.worst_start))
    elif args.fixed_cycle is not None:
        raise AnalyzerError("--fixed-cycle replays a pose's strategy within the fixed cycle: it needs --pose P")
    if args.fixed_cycle is not None:  # (the cycle is the count: it is what the yields are within)
        if args.wobbles is not None:
            raise AnalyzerError("--fixed-cycle wobbles every step the feeder's --wobbles-per-step times, "
                                "not --wobbles")
        wobbles = repetitions
    elif args.wobbles == "plan":
        wobbles = run.plan_repetitions(plan) if repetitions is None else repetitions
    else:
        wobbles = WOBBLES if args.wobbles is None else args.wobbles
    result = run.simulate_plan(plan, mesh, str(args.part), wobbles=wobbles, drops=args.drops, seed=args.seed,
                               gif=args.gif, ramp_s=args.ramp, schedule=schedule)
    if result is None:
        raise AnalyzerError(f"{args.part}: the plan has no strategy to replay")
    scan = run.scan_tilts(plan, mesh, str(args.part), args.scan, wobbles=wobbles, drops=args.drops,
                          seed=args.seed, ramp_s=args.ramp) if args.scan else None
    if args.json:
        doc = result.to_dict()
        if scan is not None:
            doc["tilt_scan"] = [row.to_dict() for row in scan]
        sys.stdout.write(dumps(doc))
    else:
        import mujoco

        sys.stdout.write(replay_text(result, mujoco.__version__))
        if scan is not None:
            sys.stdout.write(scan_text(scan))
        if args.gif:
            sys.stdout.write(f"  animation: {args.gif}\n")
    return 0


DEMO_CATALOG, DEMO_OUT = Path("catalogs/demo"), Path("reports/demo")


def _render(out: Path, jobs: int, pdf: str, time_limit_s: float | None = None,
            memory_limit_mb: float | None = None) -> dict:
    from .report import render_reports  # the reports are optional at import time
    return render_reports(out, jobs=jobs, pdf=pdf, log=sys.stderr, time_limit_s=time_limit_s,
                          memory_limit_mb=memory_limit_mb)


def summary_text(result, catalog_arg: str, limit: int = 8) -> str:
    """The one-screen end-of-run summary."""
    from .compare import comparison_lines

    c, n = result.counts, len(result.rows)
    lines = [f"analyzer run: {catalog_arg} -> {result.out}",
             f"  {n} parts: {c['ok']} ok, {c['flagged']} flagged, {c['error']} failed"
             f"   ({result.computed} analysed, {result.cached} cached) in {result.seconds:.1f} s"]
    if result.flagged:
        lines.append("  flagged:")
        lines += [f"    {part:<28} {flags.replace(';', ', ')}" for part, flags in result.flagged[:limit]]
        if len(result.flagged) > limit:
            lines.append(f"    … and {len(result.flagged) - limit} more (summary.csv)")
    failed = [r for r in result.rows if r["status"] == "error"]
    if failed:
        lines.append("  failed:")
        for r in failed[:limit]:
            err = r["error"] if len(r["error"]) <= 100 else r["error"][:99] + "…"
            lines.append(f"    {r['part']:<28} {err}")
        if len(failed) > limit:
            lines.append(f"    … and {len(failed) - limit} more (summary.csv)")
    if result.comparison is not None:
        lines.append(f"  since {result.comparison['previous']}:")
        lines += comparison_lines(result.comparison)
    if result.report_error:
        lines.append(f"  reports FAILED: {result.report_error}")
    elif result.report is not None:
        lines.append(f"  report: {result.out / 'index.html'} (written in {result.report_seconds:.1f} s)")
        if result.report.get("not_drawn"):
            lines.append(f"  not drawn within the per-part limits (a page says why): "
                         f"{', '.join(result.report['not_drawn'])}")
    lines.append(f"  results: {result.out / 'summary.csv'}")
    return "\n".join(lines) + "\n"


def cmd_run(args) -> int:
    from .catalog import load_catalog
    from .pipeline import run_catalog

    if args.catalog is None:
        catalog_dir, out = DEMO_CATALOG, Path(args.out) if args.out else DEMO_OUT
        if not catalog_dir.is_dir():
            raise ValueError(f"no CATALOG given and {catalog_dir} does not exist here ({os.getcwd()}); "
                             "pass a catalog folder or run from the analyzer checkout")
    else:
        catalog_dir = Path(args.catalog)
        out = Path(args.out) if args.out else Path("reports") / catalog_dir.resolve().name
    if args.simulate != "none":
        load_simulator()  # MuJoCo missing: one line before any work
    catalog = load_catalog(catalog_dir, time_limit_s=args.timeout, memory_limit_mb=args.memory_limit)
    catalog = dataclasses.replace(catalog, feeder=feeder_from_args(args, catalog.feeder))
    if args.model is not None:  # (a catalog-wide setting, like the feeder's)
        catalog = dataclasses.replace(catalog, params=dataclasses.replace(catalog.params, model=args.model))
    report = None if args.no_report else (lambda folder: _render(folder, args.jobs, args.pdf, catalog.time_limit_s,
                                                                   catalog.memory_limit_mb))
    result = run_catalog(catalog, out, jobs=args.jobs, backend=args.backend, scheduler=args.scheduler,
                         compare_with=args.compare, report=report, force=args.force, allow_empty=args.allow_empty,
                         dask_wait_s=args.dask_wait, simulate=args.simulate, sim_wobbles=args.sim_wobbles)
    sys.stdout.write(summary_text(result, str(catalog_dir)))
    if result.report_error:
        print(f"analyzer: error: the reports failed: {result.report_error}", file=sys.stderr)
        return 2
    tripped = fail_on_parts(result.rows, args.fail_on)
    if tripped:
        print(fail_on_text(tripped, args.fail_on), file=sys.stderr)
        return 1
    return 0


def fail_on_parts(rows: list, fail_on: str | None) -> list:
    """The rows that make ``--fail-on fail_on`` exit 1: failed parts, and with "flagged"
    flagged ones too."""
    if fail_on is None:
        return []
    return [r for r in rows if r["status"] == "error" or fail_on == "flagged" and r["flags"]]


def fail_on_text(tripped: list, fail_on: str, limit: int = 20) -> str:
    """One line naming the parts that tripped ``--fail-on`` and why."""
    def why(r):
        return "failed" if r["status"] == "error" else r["flags"].replace(";", ", ")
    named = "; ".join(f"{r['part']} ({why(r)})" for r in tripped[:limit])
    more = f"; … and {len(tripped) - limit} more (summary.csv)" if len(tripped) > limit else ""
    return f"analyzer: --fail-on {fail_on}: {len(tripped)} part{'s' if len(tripped) > 1 else ''}: {named}{more}"


def cmd_report(args) -> int:
    from .outdir import is_results_folder, output_lock

    out = Path(args.results)
    if not (out / "summary.csv").is_file() or not is_results_folder(out):
        raise ValueError(f"{out}: not a results folder (no summary.csv, or not written by analyzer); "
                         "make one with 'analyzer run'")
    with output_lock(out):
        written = _render(out, args.jobs, args.pdf, args.timeout, args.memory_limit)
    print(f"report: {written['index']} ({len(written['parts'])} part pages)")
    if written.get("pdf"):
        print(f"pdf:    {written['pdf']}")
    if written["not_drawn"]:
        print(f"not drawn within the per-part limits (a page says why): {', '.join(written['not_drawn'])}")
    return 0


def _jobs(text: str) -> int:
    n = int(text)
    if n == 0 or n < -1:
        raise argparse.ArgumentTypeError(f"--jobs must be a positive number of processes or -1 (all cores), got {text}")
    return n


def _positive(option: str, unit: str):
    def parse(text: str) -> float:
        try:
            x = float(text)
        except ValueError:
            x = float("nan")
        if not (x > 0 and x != float("inf")):
            raise argparse.ArgumentTypeError(f"{option} must be a positive number of {unit}, got {text}")
        return x
    return parse


def _count(option: str):
    def parse(text: str) -> int:
        try:
            n = int(text)
        except ValueError:
            n = 0
        if n < 1:
            raise argparse.ArgumentTypeError(f"{option} must be a positive whole number, got {text}")
        return n
    return parse


def _wobbles(text: str):
    """--wobbles K, or "plan": each step's repetitions from the plan."""
    return "plan" if text == "plan" else _count("--wobbles")(text)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="analyzer", description="Tilting-table orientation planner for part meshes.")
    parser.add_argument("--version", action="version", version=f"analyzer {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("plan", help="plan one part and print the result")
    p.add_argument("part", nargs="?", help="mesh file (STL, OBJ, PLY, OFF, GLB, ...) or 2-D drawing (SVG, DXF, CSV)")
    p.add_argument("--polygon", metavar="'X1,Y1;X2,Y2;...'", help="plan this polygon on a table tilted left or right")
    p.add_argument("--section", metavar="normal=NX,NY,NZ[,point=PX,PY,PZ]",
                   help="plan the mesh's cross-section by this plane (the part in a track), tilted left or right")
    p.add_argument("--json", action="store_true", help="print the JSON document instead of the answer")
    p.add_argument("--verbose", action="store_true", help="after the answer, list faces, transition angles and actions")
    p.add_argument("--com", type=_com, metavar="X,Y,Z",
                   help="centre of mass in mesh coordinates (default: the mesh's own); X,Y for a planar profile")
    p.add_argument("--initial", type=_face_ids, metavar="IDS",
                   help="face ids the part may start on (default: every resting face)")
    p.add_argument("--target", help="face ids '3,5' or a direction 'normal=0,0,-1' to reach")
    p.add_argument("--target-tol", type=float, default=5.0, metavar="DEG",
                   help="angle tolerance of a --target direction (default 5)")
    p.add_argument("--same-poses", type=_face_groups, metavar="IDS;IDS",
                   help="faces whose poses are the same for assembly, e.g. '0,1;2,3' (merged poses)")
    p.add_argument("--marked-faces", type=_face_groups, metavar="IDS;IDS",
                   help="faces carrying a marking, one group per kind, e.g. '0' or '0;1': only rotations mapping "
                        "each group onto itself make poses the same")
    p.add_argument("--distinct-faces", action="store_true",
                   help="ignore the part's symmetry: every resting face is a pose of its own")
    p.add_argument("--full-lists", action="store_true",
                   help="with --json: the faces, transitions and classes record lists also for parts above "
                        "2,000 hull faces (whose documents hold them as columns and the class tree)")
    p.add_argument("--rigid-assembly", action="store_true",
                   help="the file's bodies are held together: plan them as one part even if a gap separates them")
    add_plan_options(p)
    d = Feeder()
    add_feeder_options(p, f"defaults: {d.tilt_accuracy_deg:g}°, {d.max_tilt_deg:g}°, {d.max_wobbles} wobbles, "
                          f"{d.wobble_s:g} s, q = {d.settle_probability:g}, {d.max_repetitions} repetitions, "
                          f"yield {d.min_yield:g}, {d.wobbles_per_step} wobbles a step")
    p.set_defaults(func=cmd_plan)

    m = sub.add_parser("simulate", help="replay the part's recommended strategy in MuJoCo (the 'sim' extra)",
                       description="Replay the recommended strategy of PART in a rigid-body simulator from every "
                                   "resting face (or --drops random drops): K random-axis wobbles per step; reports "
                                   "how often the part ends as planned and the transitions outside the plan's model.")
    m.add_argument("part", help="mesh file (STL, OBJ, PLY, OFF, GLB, ...)")
    m.add_argument("--com", type=_floats(3, "--com"), metavar="X,Y,Z",
                   help="centre of mass in mesh coordinates (default: the mesh's own)")
    m.add_argument("--target", help="face ids '3,5' or a direction 'normal=0,0,-1' to reach")
    m.add_argument("--target-tol", type=float, default=5.0, metavar="DEG",
                   help="angle tolerance of a --target direction (default 5)")
    m.add_argument("--wobbles", type=_wobbles, metavar="K|plan",
                   help=f"wobbles per step (default {WOBBLES}); 'plan': each step's repetitions as the plan gives them")
    m.add_argument("--drops", type=_count("--drops"), metavar="N",
                   help="start from N random drops instead of every resting face")
    m.add_argument("--seed", type=int, default=0, help="random seed of yaws, drops and wobble directions (default 0)")
    m.add_argument("--json", action="store_true", help="print the JSON result instead of text")
    m.add_argument("--gif", metavar="PATH", help="also write an animation of one start (one wobble per step)")
    m.add_argument("--ramp", type=float, metavar="S",
                   help="seconds of each tilt ramp of the simulated table, the part scaled to 1 m across (default: "
                        "the simulator's 2, or for --model dynamic the speed its plans are valid for, "
                        f"{MIN_RAMP_T0:.3g} natural times sqrt(size/g))")
    m.add_argument("--pose", type=int, metavar="P",
                   help="replay pose P's best-yield strategy (--model dynamic; the document's best_yields) instead "
                        "of the recommended one: how often the part ends in pose P")
    m.add_argument("--fixed-cycle", type=_count("--fixed-cycle"), nargs="?", const=0, metavar="STEPS",
                   help="with --pose P: replay instead P's best strategy within the feeder's fixed cycle "
                        "(best_yields.fixed_cycle; at most STEPS steps, default its best), each step wobbled "
                        "--wobbles-per-step times")
    m.add_argument("--worst-start", action="store_true",
                   help="with --pose P: the best strategy for the worst face a part may start on "
                        "(best_yields' worst_start_strategy; with --fixed-cycle, best_yields.fixed_cycle's "
                        "worst_start_front) instead of for the start distribution")
    m.add_argument("--scan", type=_count("--scan"), metavar="N",
                   help="also replay each step at N tilts across its window (N replays per step): "
                        "where in the window the plan holds on the simulated table")
    add_plan_options(m)
    add_feeder_options(m, f"default {d.tilt_accuracy_deg:g}°, {d.max_tilt_deg:g}°, {d.max_wobbles}")
    m.set_defaults(func=cmd_simulate)

    r = sub.add_parser("run", help="analyse every part of a catalog folder into a results folder",
                       description="Analyse a catalog (a folder of meshes, optional catalog.toml; see docs/catalog.md). "
                                   f"Without CATALOG: {DEMO_CATALOG} into {DEMO_OUT}, relative to the current directory.")
    r.add_argument("catalog", nargs="?", help=f"catalog folder (default {DEMO_CATALOG})")
    r.add_argument("--out", help=f"results folder (default {DEMO_OUT} for the demo, else reports/<catalog name>)")
    r.add_argument("--jobs", type=_jobs, default=-1, metavar="N", help="worker processes (default -1: all cores)")
    r.add_argument("--backend", choices=["loky", "dask"], default="loky",
                   help="loky: processes on this machine (default); dask: a Dask cluster (--scheduler)")
    r.add_argument("--scheduler", metavar="ADDR", help="Dask scheduler address for --backend dask, e.g. tcp://host:8786")
    r.add_argument("--model", choices=["physical", "paper", "dynamic"],
                   help="transition model of every part (default: catalog.toml's model, else physical)")
    r.add_argument("--timeout", type=_positive("--timeout", "seconds"), metavar="SECONDS",
                   help="per-part time limit (default: catalog.toml's time_limit_s, else 300)")
    r.add_argument("--memory-limit", type=_positive("--memory-limit", "MiB"), metavar="MB",
                   help="per-part memory limit in MiB (default: catalog.toml's memory_limit_mb, else 4096)")
    r.add_argument("--fail-on", choices=["flagged", "error"],
                   help="exit 1 if any part failed (error) or failed or is flagged (flagged)")
    r.add_argument("--compare", metavar="DIR", help="a previous results folder: list what changed since")
    r.add_argument("--simulate", choices=["flagged", "all", "none"], default="none",
                   help="replay the plans of the flagged parts, or all, in MuJoCo (the 'sim' extra; seed 0) within "
                        "the per-part time limit: summary column sim_success (default none)")
    r.add_argument("--sim-wobbles", type=_count("--sim-wobbles"), default=15, metavar="K",
                   help="wobbles per step of --simulate's replays (default 15)")
    r.add_argument("--pdf", choices=["all", "flagged", "none"], default="all",
                   help="parts in report.pdf (default all)")
    r.add_argument("--no-report", action="store_true",
                   help="write the results only, no HTML/PDF reports (an earlier run's are removed)")
    r.add_argument("--force", action="store_true",
                   help="use --out even if it is a non-empty folder that is not a results folder")
    r.add_argument("--allow-empty", action="store_true",
                   help="a catalog without parts is not an error (default: exit 2, e.g. for an unmounted share)")
    r.add_argument("--dask-wait", type=_positive("--dask-wait", "seconds"), default=DASK_WAIT_S, metavar="SECONDS",
                   help=f"with --backend dask: give up when the scheduler cannot be reached, or has had no worker, "
                        f"for this long (default {DASK_WAIT_S:g})")
    add_feeder_options(r, "overrides catalog.toml's [feeder]")
    r.set_defaults(func=cmd_run)

    q = sub.add_parser("report", help="(re)write the HTML/PDF reports of a results folder")
    q.add_argument("results", help="results folder written by 'analyzer run'")
    q.add_argument("--jobs", type=_jobs, default=-1, metavar="N", help="worker processes (default -1: all cores)")
    q.add_argument("--pdf", choices=["all", "flagged", "none"], default="all", help="parts in report.pdf (default all)")
    q.add_argument("--timeout", type=_positive("--timeout", "seconds"), metavar="SECONDS",
                   help="per-part time limit of drawing a part's page (default: the run's, run.json)")
    q.add_argument("--memory-limit", type=_positive("--memory-limit", "MiB"), metavar="MB",
                   help="per-part memory limit in MiB of drawing a part's page (default: the run's, run.json)")
    q.set_defaults(func=cmd_report)
    return parser


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised like SIGINT's KeyboardInterrupt so that it unwinds the same way:
    workers and analyses stopped, the lock released, finished parts kept."""


def _terminate(signum, frame):
    raise Terminated()


def _kept(args) -> str:
    """What a stopped command leaves: a results folder's finished parts (or pages) are
    kept and the next run resumes; one part planned or simulated leaves nothing."""
    return {"run": "; finished parts are kept, run again to resume",
            "report": "; finished pages are kept, run again to resume"}.get(args.command, "")


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command == "plan" and args.com is not None and len(args.com) == 2:
        from .planar.part import is_drawing
        if not (args.polygon or args.section or is_drawing(args.part)):
            parser.error(f"argument --com: --com must be 3 comma-separated finite numbers for a mesh "
                         f"(2 for a planar profile), got {','.join(f'{v:g}' for v in args.com)!r}")
    previous = signal.signal(signal.SIGTERM, _terminate)
    try:
        return args.func(args)
    except (AnalyzerError, ValueError) as exc:
        print(f"analyzer: error: {exc}", file=sys.stderr)
        return 2
    except Terminated:
        print(f"analyzer: terminated (SIGTERM){_kept(args)}", file=sys.stderr)
        return 128 + signal.SIGTERM
    except KeyboardInterrupt:
        print(f"analyzer: interrupted{_kept(args)}", file=sys.stderr)
        return 130
    finally:
        signal.signal(signal.SIGTERM, previous)


if __name__ == "__main__":
    sys.exit(main())
