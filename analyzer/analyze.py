"""One part, end to end: mesh -> faces -> angles -> spectrum -> classes -> strategies.

``analyze_part`` is pure apart from reading the mesh when given a path; everything it
returns is a frozen dataclass or a read-only numpy array.  Degrees at this interface,
radians inside.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import trimesh

from .advice import ADVICE_BUDGET
from .angles import MODELS as STATIC_MODELS
from .angles import Transitions, transition_angles
from .beliefs import BeliefPlanner
from .classes import ClassHierarchy, class_hierarchy
from .dynamics import RESTITUTION, rigid_part
from .errors import GeometryError
from .feeder import Feeder
from .frozen import ReadOnlyArrays
from .hull import Faces, hull_faces
from .margins import DEFAULT_COM_TOLERANCE, PlanMargins, angle_spread, parse_com_tolerance, part_size, \
    plan_margins, tolerance_radius
from .mass import center_of_mass, gyration
from .meshio import load_mesh
from .poses import PoseDeclaration, Poses, part_poses
from .probability import WOBBLINGS, DynamicWobbling, PartProbabilities, Wobbling, plan_wobbling
from .spectrum import Spectrum, angle_spectrum, margin_tilts
from .strategy import Planner, Strategy
from .sweep import sample_wobbles, wobble_table
from .symmetry import DEFAULT_TOL as SYMMETRY_TOL
from .threads import one_blas_thread
from .wobbles import WobbleGraphs, wobble_graphs

#: Transition models: the quasi-static ones of angles.py, and the dynamic one.
MODELS = STATIC_MODELS + ("dynamic",)


@dataclass(frozen=True)
class PlanParams:
    """Planner settings (degrees where angles; tolerances documented in README).

    model:            "physical" (edge segment, default), "paper" (edge line, section 6) or
                      "dynamic" (tips carry momentum across edges; docs/theory.md).
    restitution:      the dynamic model's coefficient of restitution in [0, 1] (the
                      post-impact rate relative to Housner's; unused by the others).
    coplanar_tol_deg: adjacent hull facets closer than this angle are one face.
    merge_tol:        hull facets whose planes are this close, relative to the part's
                      bounding-box diagonal, are one face.
    angle_tol_deg:    transition angles within this of the smallest of their group are
                      one level of the spectrum.
    stable_tol:       the centre of mass's foot within this distance (relative to the
                      part size) of a face's boundary counts as on it (stable, angle 0).
    symmetry_tol:     a rotation about the centre of mass is a symmetry of the part when it
                      moves every hull face to within this distance (relative to the part
                      size) of another face's plane (symmetry.py); related faces are one pose.
    budget:           search steps for the exact shortest-strategy searches of one part
                      (shared out over its minimal outcomes and target, each at least a tenth;
                      and as much again over the searches its poses need, poses.py).
    com_tolerance:    how far the real centre of mass may lie from the nominal one: a length
                      in mesh units (0.2) or a percentage of the part's diameter ("1%").
                      Tilts are chosen to work for every centre of mass within it, and a
                      plan whose COM margin is smaller is flagged (margins.py).
    advice_budget:    how many times a flagged part may be planned again to find and check
                      what would fix it (advice.py); 0: no advice.
    units:            the unit of the mesh's coordinates ("mm", "in", ...; None: not given):
                      turns the dynamic model's natural times into seconds (table_speed.py).
    """

    model: str = "physical"
    restitution: float = RESTITUTION
    coplanar_tol_deg: float = 0.01
    merge_tol: float = 1e-6
    angle_tol_deg: float = 1e-3
    stable_tol: float = 1e-9
    budget: int = 200_000
    symmetry_tol: float = SYMMETRY_TOL
    com_tolerance: float | str = DEFAULT_COM_TOLERANCE
    advice_budget: int = ADVICE_BUDGET
    units: str | None = None

    def __post_init__(self):
        if self.model not in MODELS:
            raise ValueError(f"unknown transition model {self.model!r}; choose one of {', '.join(MODELS)}")
        for name in ("coplanar_tol_deg", "merge_tol", "angle_tol_deg", "stable_tol", "symmetry_tol"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and np.isfinite(value) and value >= 0):
                raise ValueError(f"{name} must be a non-negative number, got {value!r}")
        if not (isinstance(self.restitution, (int, float)) and 0 <= self.restitution <= 1):
            raise ValueError(f"restitution must be a number in [0, 1], got {self.restitution!r}")
        for name, low in (("budget", 1), ("advice_budget", 0)):
            value = getattr(self, name)
            if not (isinstance(value, int) and not isinstance(value, bool) and value >= low):
                raise ValueError(f"{name} must be an integer >= {low}, got {value!r}")
        if self.units is not None and not isinstance(self.units, str):
            raise ValueError(f"units must be a string such as 'mm', got {self.units!r}")
        object.__setattr__(self, "com_tolerance", parse_com_tolerance(self.com_tolerance))

    def as_dict(self) -> dict:
        return asdict(self)


#: The defaults of an ``analyze_part`` call, made once (the records are frozen, and
#: checking their settings costs a part's fixed time again on every call).
_DEFAULT_PARAMS, _DEFAULT_FEEDER, _NO_DECLARATION = PlanParams(), Feeder(), PoseDeclaration()


@dataclass(frozen=True)
class Target:
    """What the user wants the part to rest on: explicit face ids, or every resting face
    whose outward normal lies within ``tol_deg`` of ``normal`` (mesh coordinates)."""

    faces: tuple = ()
    normal: tuple | None = None
    tol_deg: float = 5.0

    @staticmethod
    def parse(text: str, tol_deg: float = 5.0) -> "Target":
        """'3,5' (face ids) or 'normal=0,0,-1' (a direction)."""
        text = text.strip()
        try:
            if text.startswith("normal="):
                vec = tuple(float(v) for v in text[len("normal="):].split(","))
                if len(vec) != 3 or not np.linalg.norm(vec) > 0:
                    raise ValueError
                return Target(normal=vec, tol_deg=tol_deg)
            return Target(faces=tuple(int(v) for v in text.split(",")))
        except ValueError:
            raise ValueError(f"target {text!r}: expected face ids like '3,5' or a direction like 'normal=0,0,-1'") from None

    def resolve(self, faces: Faces, resting: np.ndarray) -> tuple:
        """(face ids, nearest): the target's faces, and for a direction the resting face
        whose outward normal is nearest to it as (face id, angle in radians)."""
        if self.normal is None:
            bad = [f for f in self.faces if not 0 <= f < faces.n]
            if bad:
                raise ValueError(f"target face ids {bad} do not exist (the part has {faces.n} faces)")
            return tuple(sorted(set(self.faces))), None
        d = np.asarray(self.normal, dtype=float)
        d /= np.linalg.norm(d)
        cos = np.clip(faces.normals @ d, -1.0, 1.0)
        close = cos >= np.cos(np.radians(self.tol_deg))
        ids = np.flatnonzero(resting)
        nearest = int(ids[np.argmax(cos[ids])])
        return tuple(np.flatnonzero(close & resting).tolist()), (nearest, float(np.arccos(cos[nearest])))


@dataclass(frozen=True)
class TargetResult:
    """faces: the target's resting faces; strategy: the shortest strategy into them, or
    None; nearest: for a direction target, (face id, angle in radians) of the resting face
    whose normal is nearest to the direction."""

    faces: tuple
    strategy: Strategy | None
    nearest: tuple | None = None


@dataclass(frozen=True, eq=False)
class PartPlan(ReadOnlyArrays):
    """Everything the planner concludes about one part (see serialize.plan_to_dict)."""

    params: PlanParams
    faces: Faces
    com: np.ndarray
    com_source: str
    warnings: tuple
    transitions: Transitions
    spectrum: Spectrum
    hierarchy: ClassHierarchy
    initial: tuple
    outcomes: tuple  # Strategy per minimal outcome
    orientable: tuple  # (face, Strategy) pairs
    target: TargetResult | None = None
    n_triangles: int = 0
    watertight: bool = True
    feeder: Feeder = Feeder()
    feasible_outcomes: tuple = ()  # Strategy per minimal outcome of the feeder's own levels
    poses: Poses | None = None  # the resting faces up to the part's symmetry, and the answers in poses
    margins: PlanMargins | None = None  # COM margins of every strategy above (margins.py)
    gyration: np.ndarray | None = None  # dynamic model: central inertia per unit mass
    inertia_source: str | None = None   # "mesh", "hull" or "given"
    wobbles: WobbleGraphs | None = None  # dynamic model: its actions (also ``hierarchy``)
    probabilities: PartProbabilities | None = None  # drop, tilts, per-strategy odds (probability.py)


def analyze_part(mesh_or_path, com=None, params: PlanParams | None = None, initial=None, target=None,
                 feeder: Feeder | None = None, declared_poses: PoseDeclaration | None = None,
                 rigid_assembly: bool = False, inertia=None) -> PartPlan:
    """Plan one part for a feeder.

    mesh_or_path: a path trimesh can read, a ``trimesh.Trimesh``, an (n, 3) array of
                  points (taken as the vertices of a convex part), the ``Faces`` of a hull
                  already computed (then ``com`` is required), or a ``PartPlan`` of the
                  part to plan again (its faces, and its centre of mass unless ``com`` is
                  given; with both and the settings unchanged, its transitions and classes,
                  which no feeder limit changes).
    com:          centre of mass override (mesh coordinates); default: the mesh's own.
    initial:      face ids the part may start on (default: every resting face).
    target:       a ``Target`` or a string for ``Target.parse``.
    feeder:       the table's limits (default ``Feeder()``): strategies whose every step it
                  can perform are preferred, and recommended tilts stay below its maximum.
    declared_poses: what the designer declares about the part's poses (``PoseDeclaration``:
                  faces whose poses are the same, markings, or no symmetry at all).
    inertia:      the dynamic model's central inertia tensor per unit mass (3 x 3, mesh
                  units squared, mesh axes); default: the uniform solid's.
    rigid_assembly: a file's bodies separated by a gap are planned as one part (declared
                  held together) instead of refused (``meshio.load_mesh``).
    Errors about a file's geometry start with its path.
    """
    try:
        with one_blas_thread():
            return _analyze(mesh_or_path, com, params, initial, target, feeder, declared_poses, rigid_assembly,
                            inertia)
    except GeometryError as exc:
        if isinstance(mesh_or_path, (str, Path)) and not str(exc).startswith(f"{mesh_or_path}: "):
            raise GeometryError(f"{mesh_or_path}: {exc}") from None
        raise


def _analyze(mesh_or_path, com, params, initial, target, feeder, declared_poses, rigid_assembly, inertia) -> PartPlan:
    params = params or _DEFAULT_PARAMS
    feeder = feeder or _DEFAULT_FEEDER
    mesh = None
    again = mesh_or_path if isinstance(mesh_or_path, PartPlan) else None
    if again is not None:  # planning a part again (advice.py): its hull, and its COM unless given
        mesh_or_path, com = again.faces, again.com if com is None else com
    if isinstance(mesh_or_path, Faces):
        if com is None:
            raise ValueError("planning from hull faces needs the centre of mass")
        faces = mesh_or_path
    else:
        if isinstance(mesh_or_path, (str, Path)):
            mesh = load_mesh(mesh_or_path, rigid_assembly=rigid_assembly)
        elif isinstance(mesh_or_path, trimesh.Trimesh):
            mesh = mesh_or_path
        points = np.asarray(mesh.vertices if mesh is not None else mesh_or_path, dtype=np.float64)
        faces = hull_faces(points, params.coplanar_tol_deg, params.merge_tol)
    if mesh is None and com is None:
        mesh = trimesh.Trimesh(points, process=False).convex_hull
    c, com_source, warnings = center_of_mass(mesh, faces, com)
    # The loader's repairs (dropped degenerate triangles, re-wound faces) are worth saying.
    warnings = list(mesh.metadata.get("warnings", [])) + warnings if mesh is not None else warnings
    if not np.all(np.isfinite(c)):
        raise GeometryError("the centre of mass is not finite")
    # The same part, centre of mass and settings: the same transitions and classes.
    same = again is not None and np.array_equal(c, again.com) and params == again.params
    J = inertia_source = graphs = rigid = samples = None
    if params.model == "dynamic":
        trans = again.transitions if same else transition_angles(faces, c, "physical", params.stable_tol)
        if again is not None and inertia is None and again.gyration is not None:
            J, inertia_source = again.gyration, again.inertia_source  # the part's own, not its hull's
        else:
            J, inertia_source = gyration(mesh, faces, inertia)
        if same:
            graphs = again.wobbles
        else:
            rigid = rigid_part(faces, c, J, params.restitution, params.stable_tol)
            resting_ids = np.flatnonzero(trans.stable)
            samples = sample_wobbles(rigid, resting_ids)
            graphs = wobble_graphs(wobble_table(rigid, resting_ids, samples), faces.n, resting_ids,
                                   np.radians(params.angle_tol_deg))
        spectrum = _dynamic_spectrum(graphs, trans.angle, feeder.max_tilt)
        hier = graphs
    else:
        trans = again.transitions if same else transition_angles(faces, c, params.model, params.stable_tol)
        # Tilts that hold for every centre of mass within the tolerance (margins.py).
        size = part_size(faces)
        com_radius = tolerance_radius(params.com_tolerance, size)
        spectrum = angle_spectrum(trans.angle, np.radians(params.angle_tol_deg), feeder.max_tilt,
                                  spread=angle_spread(trans, com_radius))
        hier = again.hierarchy if same else class_hierarchy(faces.n, trans, spectrum)
    feasible = (np.flatnonzero(feeder.can_perform(spectrum.window_lo[1:], spectrum.window_hi[1:])) + 1).tolist()
    if graphs is not None:
        planner = BeliefPlanner(graphs, params.budget, feasible=feasible)
    else:
        planner = Planner(hier, spectrum, params.budget, feasible=feasible)

    resting = hier.resting
    if initial is None:
        init_bits = planner.resting
    else:
        init = sorted(set(int(f) for f in initial))
        bad = [f for f in init if not (0 <= f < faces.n and resting[f])]
        if bad or not init:
            raise ValueError(f"initial faces {bad or init} are not resting faces of the part")
        init_bits = planner.encode(init)

    # The part's wobbles (probability.py), made before the searches: the dynamic planner
    # ranks equally short strategies by their expected wobbles.  Planned again with the
    # same centre of mass (another feeder): the same drop model and kernels.
    wobbling = no_odds = None
    try:
        if same and again in WOBBLINGS:
            wobbling = WOBBLINGS[again].for_feeder(feeder)
        elif graphs is None:
            wobbling = Wobbling(faces, trans, c, feeder)
        elif samples is None:  # the same part again, whose probabilities had failed
            wobbling = plan_wobbling(again).for_feeder(feeder)
        else:
            wobbling = DynamicWobbling(faces, trans, c, feeder, rigid, samples)
    except GeometryError as exc:
        no_odds = exc
    if graphs is not None and wobbling is not None:
        arriving = None if initial is None else planner.decode(init_bits)

        def rank(actions, sp=spectrum):
            try:
                return wobbling.expected_wobbles(sp, graphs, actions, arriving)
            except GeometryError:  # (the tilt choice below fails too, and the plan says so)
                return 0.0
        planner.rank = rank

    # The budget is the part's: shared out over its searches (each gets at least a tenth),
    # so a part with many minimal outcomes stays bounded.
    minimal = planner.minimal_outcomes(init_bits)
    share = max(params.budget // max(len(minimal) + (target is not None), 1), params.budget // 10)
    outcomes = []
    for o in minimal:
        s = planner.shortest(init_bits, o, share)
        if s is not None:
            outcomes.append(s)
    orientable = tuple((s.outcome[0], s) for s in outcomes if len(s.outcome) == 1)
    # What this feeder can force: the minimal outcomes of its own levels (the same as the
    # outcomes above when each of those has a feasible strategy).
    own = planner.feasible_planner
    feasible_outcomes = tuple(s for s in (own.shortest(init_bits, o, share) for o in own.minimal_outcomes(init_bits))
                              if s is not None)

    target_result = None
    if target is not None:
        if isinstance(target, str):
            target = Target.parse(target)
        tfaces, nearest = target.resolve(faces, resting)
        strat = planner.shortest(init_bits, planner.encode(tfaces), share) if tfaces else None
        target_result = TargetResult(faces=tfaces, strategy=strat, nearest=nearest)
        if not tfaces:
            warnings.append(f"no resting face has its outward normal within {target.tol_deg:g}° of the target "
                            f"direction; the nearest is face {nearest[0]} at {np.degrees(nearest[1]):.2f}°")

    # -- poses: the resting faces up to the part's symmetry, every answer in poses (poses.py)
    poses = part_poses(faces, c, resting, params.symmetry_tol, declared_poses or _NO_DECLARATION, planner,
                       init_bits, tuple(outcomes), None if target_result is None else target_result.faces,
                       None if target_result is None else target_result.strategy, params.budget)
    strategies = list(outcomes) + list(feasible_outcomes) + ([target_result.strategy] if target_result else []) \
        + [s for _, s in poses.orientable] + [poses.target_strategy]

    # -- how often and how long (probability.py): each used action's tilt, chosen inside the
    # robust window to settle the part fastest (before the margins, which are those of these
    # tilts), then the drop distribution and every strategy's odds, the margins' robust
    # alternatives too.  The dynamic model's kernel follows its falls; its ties go to its
    # spectrum's tilts, chosen against momentum.
    if wobbling is not None:
        try:
            spectrum = wobbling.tilts(spectrum, hier, [s for s in strategies if s is not None])
        except GeometryError as exc:
            wobbling, no_odds = None, exc
    if no_odds is not None:
        warnings.append(f"no drop or wobble probabilities: {no_odds}")

    # -- centre-of-mass margins of every strategy above, faces' and poses' (margins.py): tilts
    # set exactly, and off by half the feeder's tilt accuracy.  (They follow the quasi-static
    # angles: none for the dynamic model.)
    margins = None if graphs is not None else plan_margins(
        faces, c, trans, spectrum, hier, planner.decode(init_bits), strategies, com_radius,
        np.radians(feeder.tilt_accuracy_deg) / 2, params.model, params.stable_tol, size,
        planner=planner, budget=share)
    probabilities = None
    if wobbling is not None:
        reported = [s for s in strategies if s is not None]
        if margins is not None:
            reported += [a for a in (margins.alternative(s) for s in reported) if a is not None]
        probabilities = wobbling.probabilities(spectrum, hier, reported,
                                               None if initial is None else planner.decode(init_bits))
        warnings += probabilities.notes

    plan = PartPlan(
        params=params, faces=faces, com=c, com_source=com_source, warnings=tuple(warnings),
        transitions=trans, spectrum=spectrum, hierarchy=hier, initial=planner.decode(init_bits),
        outcomes=tuple(outcomes), orientable=orientable, target=target_result,
        n_triangles=0 if mesh is None else len(mesh.faces),
        watertight=bool(mesh is not None and mesh.is_watertight),
        feeder=feeder, feasible_outcomes=feasible_outcomes, poses=poses, margins=margins,
        gyration=J, inertia_source=inertia_source, wobbles=graphs, probabilities=probabilities,
    )
    if wobbling is not None:
        WOBBLINGS[plan] = wobbling
    return plan


def _dynamic_spectrum(graphs: WobbleGraphs, angle: np.ndarray, max_tilt: float) -> Spectrum:
    """The dynamic model's actions as a ``Spectrum``: its windows, tilts with the largest
    margin against the reachable window's ends and the hazards inside, and per (physical)
    transition the action whose window holds its angle (0 for -inf)."""
    level_of = np.zeros(len(angle), dtype=np.int64)
    finite = np.isfinite(angle)
    level_of[finite] = np.searchsorted(graphs.levels, angle[finite], side="right")
    tilt = margin_tilts(graphs.window_lo, graphs.window_hi, graphs.hazards, max_tilt)
    return Spectrum(levels=graphs.levels, level_of=level_of, window_lo=graphs.window_lo,
                    window_hi=graphs.window_hi, tilt=tilt, tilt_lo=graphs.window_lo, tilt_hi=graphs.window_hi)
