"""Command line: ``analyzer plan PART`` (one part)."""
from __future__ import annotations

import argparse
import sys

from .analyze import PlanParams, Target, analyze_part
from .errors import AnalyzerError
from .serialize import dumps, plan_to_dict
from .text import plan_table


def _floats(text: str, n: int, what: str) -> tuple:
    try:
        vals = tuple(float(v) for v in text.split(","))
    except ValueError:
        vals = ()
    if len(vals) != n:
        raise argparse.ArgumentTypeError(f"{what} must be {n} comma-separated numbers, got {text!r}")
    return vals


def add_plan_options(p: argparse.ArgumentParser) -> None:
    """Planner options shared by ``plan`` and ``run`` (defaults from PlanParams)."""
    d = PlanParams()
    p.add_argument("--model", choices=["physical", "paper"], default=d.model,
                   help="transition model: edge segment (physical, default) or edge line (paper)")
    p.add_argument("--coplanar-tol", type=float, default=d.coplanar_tol_deg, metavar="DEG",
                   help=f"merge adjacent hull facets closer than this angle (default {d.coplanar_tol_deg})")
    p.add_argument("--merge-tol", type=float, default=d.merge_tol, metavar="REL",
                   help=f"merge hull facets whose planes are this close, relative to the part size (default {d.merge_tol})")
    p.add_argument("--angle-tol", type=float, default=d.angle_tol_deg, metavar="DEG",
                   help=f"transition angles this close are one action (default {d.angle_tol_deg})")
    p.add_argument("--budget", type=int, default=d.budget,
                   help=f"search steps for the exact shortest strategies (default {d.budget})")


def params_from_args(args) -> PlanParams:
    return PlanParams(model=args.model, coplanar_tol_deg=args.coplanar_tol, merge_tol=args.merge_tol,
                      angle_tol_deg=args.angle_tol, budget=args.budget)


def cmd_plan(args) -> int:
    com = _floats(args.com, 3, "--com") if args.com else None
    initial = [int(v) for v in args.initial.split(",")] if args.initial else None
    target = Target.parse(args.target, args.target_tol) if args.target else None
    plan = analyze_part(args.part, com=com, params=params_from_args(args), initial=initial, target=target)
    if args.json:
        sys.stdout.write(dumps(plan_to_dict(plan, part=str(args.part))))
    else:
        sys.stdout.write(plan_table(plan, str(args.part)))
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="analyzer", description="Tilting-table orientation planner for part meshes.")
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("plan", help="plan one part and print the result")
    p.add_argument("part", help="mesh file (STL, OBJ, PLY, OFF, GLB, ...)")
    p.add_argument("--json", action="store_true", help="print the JSON document instead of tables")
    p.add_argument("--com", help="centre of mass X,Y,Z in mesh coordinates (default: the mesh's own)")
    p.add_argument("--initial", help="face ids the part may start on (default: every resting face)")
    p.add_argument("--target", help="face ids '3,5' or a direction 'normal=0,0,-1' to reach")
    p.add_argument("--target-tol", type=float, default=5.0, metavar="DEG",
                   help="angle tolerance of a --target direction (default 5)")
    add_plan_options(p)
    p.set_defaults(func=cmd_plan)
    return parser


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except (AnalyzerError, ValueError) as exc:
        print(f"analyzer: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
