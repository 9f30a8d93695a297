"""View models: what the report shows, computed from the results folder alone.

Everything here reads the files a catalog run writes (run.json, summary.csv and the part
documents, see docs/reports.md) and nothing else, so a report can be re-rendered without
re-analysing.  Degrees throughout (the documents' unit); face ids are the documents'.
"""
from __future__ import annotations

import csv
import json
from collections import deque
from dataclasses import dataclass, field
from pathlib import Path, PurePosixPath

import numpy as np

from ..results import FLOAT_COLUMNS, INT_COLUMNS
from ..serialize import face_records, level_classes, transition_records

#: Parts with at most this many faces get the transition graphs (paper, figures 3-4).
SMALL_PART_FACES = 30


@dataclass(frozen=True)
class Row:
    """One line of summary.csv, typed; ``page`` is the part page relative to the folder."""

    part: str
    status: str
    flags: tuple
    values: dict
    json: str

    @property
    def page(self) -> str:
        return str(PurePosixPath(self.json).with_suffix(".html"))

    @property
    def stem(self) -> str:
        return PurePosixPath(self.json).stem

    @property
    def flagged(self) -> bool:
        return bool(self.flags) or self.status != "ok"


@dataclass(frozen=True)
class RunView:
    """The run manifest and the summary, rows ordered flagged/failed first, then by id."""

    out: Path
    run: dict
    rows: tuple

    @property
    def totals(self) -> dict:
        ok = [r for r in self.rows if r.status == "ok"]
        return {"parts": len(self.rows), "ok": len(ok), "flagged": sum(bool(r.flags) for r in ok),
                "error": len(self.rows) - len(ok),
                "orientable": sum((r.values.get("n_orientable") or 0) > 0 for r in ok)}

    @property
    def flag_counts(self) -> list:
        counts = {}
        for r in self.rows:
            for code in r.flags:
                counts[code] = counts.get(code, 0) + 1
        return sorted(counts.items(), key=lambda kv: (-kv[1], kv[0]))


def _typed(name: str, text: str):
    if text == "":
        return None
    if name in INT_COLUMNS:
        return int(float(text))
    if name in FLOAT_COLUMNS:
        return float(text)
    return text


def load_run(out_dir) -> RunView:
    """Read run.json and summary.csv of a results folder."""
    out = Path(out_dir)
    run = json.loads((out / "run.json").read_text(encoding="utf-8"))
    rows = []
    with open(out / "summary.csv", newline="", encoding="utf-8") as fh:
        for rec in csv.DictReader(fh):
            values = {k: _typed(k, v) for k, v in rec.items()}
            flags = tuple(c for c in (rec.get("flags") or "").split(";") if c)
            rows.append(Row(part=rec["part"], status=rec["status"], flags=flags, values=values, json=rec["json"]))
    rows.sort(key=lambda r: (not r.flagged, r.part))
    return RunView(out=out, run=run, rows=tuple(rows))


@dataclass(frozen=True)
class Step:
    """One wobble of the chosen strategy and the faces the part may rest on after it;
    ``repetitions`` (how many times to wobble, None: more than can be counted),
    ``expected_wobbles`` and ``distribution`` ([[face, p], ...] after the step) where the
    document has probabilities (``odds``; probability.py), ``robust`` the tilts that work
    for every centre of mass within the COM tolerance ([lo, hi], None if none do) where it
    has COM margins (``has_robust``; margins.py)."""

    number: int
    action: int
    tilt: float
    lo: float
    hi: float
    after: tuple
    repetitions: int | None = None
    distribution: tuple | None = None
    expected_wobbles: float | None = None
    odds: bool = False
    robust: tuple | None = None
    has_robust: bool = False


@dataclass(frozen=True)
class Level:
    """One distinct transition angle theta_k and what wobbling just above it opens."""

    action: int
    angle: float
    lo: float
    hi: float
    opened: tuple  # (from, to) face pairs whose transition first appears in G_k
    hazards: tuple = ()  # the dynamic model: tilts inside the window where its graph changes

    @property
    def width(self) -> float:
        return self.hi - self.lo


@dataclass(frozen=True, eq=False)
class PartView:
    """A part document prepared for figures and pages (ok parts; failed ones keep ``doc``)."""

    doc: dict
    row: Row
    faces: list = field(default_factory=list)
    stable: np.ndarray = None
    levels: tuple = ()
    windows: np.ndarray = None  # (m+1, 2) per action [lo, hi], degrees
    recurrent: np.ndarray = None  # (m+1, n) bool
    class_id: np.ndarray = None  # (m+1, n) int, the class's smallest face id, -1 if transient
    order: np.ndarray = None  # face ids in class-diagram order
    best: dict | None = None
    best_reason: str = ""
    steps: tuple = ()
    final: tuple = ()
    edges: tuple = ()  # (src, dst, action) arrays of the transitions

    @property
    def ok(self) -> bool:
        return self.doc.get("status") == "ok"

    @property
    def n(self) -> int:
        return len(self.faces)

    @property
    def m(self) -> int:
        return len(self.levels)

    @property
    def small(self) -> bool:
        return 0 < self.n <= SMALL_PART_FACES

    @property
    def dynamic(self) -> bool:
        """The dynamic model's plan: its actions have their own (not nested) graphs."""
        return "wobbles" in self.doc

    @property
    def margin(self) -> dict | None:
        """The recommended strategy's COM margin (margins.py), if the document has one."""
        return (self.best or {}).get("com_margin")

    @property
    def odds(self) -> bool:
        """Does the recommended strategy come with its probabilities (probability.py)?"""
        return self.best is not None and self.best.get("yield") is not None


def adjacency(n: int, src: np.ndarray, dst: np.ndarray, action: np.ndarray) -> list:
    """Per face, its transitions as (action that first allows it, destination face)."""
    adj = [[] for _ in range(n)]
    for a, b, k in zip(src.tolist(), dst.tolist(), action.tolist()):
        adj[a].append((k, b))
    return adj


def wobble(adj: list, recurrent: np.ndarray, resting: np.ndarray, belief, k: int) -> tuple:
    """Faces the part may rest on after wobbling at action k from ``belief`` and settling
    flat: the resting faces of G_k's recurrent classes reachable from it (paper, sec. 9)."""
    seen = set(belief)
    queue = deque(belief)
    while queue:
        f = queue.popleft()
        for level, g in adj[f]:
            if level <= k and g not in seen:
                seen.add(g)
                queue.append(g)
    return tuple(sorted(f for f in seen if recurrent[k, f] and resting[f]))


def dynamic_wobble(action: dict, recurrent: np.ndarray, resting: np.ndarray, belief) -> tuple:
    """The dynamic model's wobble (repeated) at one action of the document: the
    recurrent faces of its one-wobble graph reachable from ``belief``; a face it may roll
    away from leads to every resting face."""
    adj: dict = {}
    for f, o in action["transitions"]:
        adj.setdefault(f, set()).add(o)
    every = set(np.flatnonzero(resting).tolist())
    for f in action["rolls_away"]:
        adj.setdefault(f, set()).update(every)
    seen, queue = set(belief), deque(belief)
    while queue:
        for g in adj.get(queue.popleft(), ()):
            if g not in seen:
                seen.add(g)
                queue.append(g)
    return tuple(sorted(f for f in seen if recurrent[f]))


def class_order(class_id: np.ndarray, first=()) -> np.ndarray:
    """Face ids sorted so that the classes of the coarsest graphs are contiguous, then
    those of finer ones within them (transient faces after the recurrent ones).  The
    quasi-static classes are nested, so every class is contiguous; the dynamic model's
    are not, so the actions ``first`` (its strategy's) are sorted on first, keeping the
    classes the strategy passes through contiguous."""
    n = class_id.shape[1]
    keys = np.where(class_id < 0, n, class_id)
    first = list(dict.fromkeys(first))
    # lexsort's primary key is the last row: the ``first`` actions (the earliest last),
    # then G_m, G_{m-1}, ... then the face id.
    return np.lexsort(np.vstack([np.arange(n)[None, :], keys, keys[first[::-1]]]))


def _dynamic_edges(doc: dict) -> tuple:
    """The dynamic model's one-wobble transitions as (from, to, action) arrays: per action
    its own moves (wobbles[k].transitions without the stays), not nested in the tilt."""
    moves = [(f, o, w["index"]) for w in doc["wobbles"] for f, o in w["transitions"] if f != o]
    src, dst, act = (np.array([m[i] for m in moves], dtype=np.int64) for i in range(3))
    return src, dst, act


def part_view(doc: dict, row: Row) -> PartView:
    """Build the view of one part document (see ``PartView``)."""
    if doc.get("status") != "ok":
        return PartView(doc=doc, row=row)
    if doc.get("planar"):
        from .planar_view import planar_view
        return planar_view(doc, row)
    faces = face_records(doc)
    n = len(faces)
    stable = np.array([f["stable"] for f in faces], dtype=bool)
    actions = doc["actions"]
    windows = np.array([a["window_deg"] for a in actions], dtype=float)
    m = len(actions) - 1
    dynamic = "wobbles" in doc
    if dynamic:  # its own actions: a stem where its one-wobble graph changes
        src, dst, act = _dynamic_edges(doc)
        hazards = [tuple(w["hazards_deg"]) for w in doc["wobbles"]]
    else:
        tr = transition_records(doc)
        src = np.array([t["from"] for t in tr], dtype=np.int64)
        dst = np.array([t["to"] for t in tr], dtype=np.int64)
        act = np.array([t["action"] for t in tr], dtype=np.int64)
        hazards = [()] * (m + 1)
    pairs = [[] for _ in range(m + 1)]
    for a, b, k in zip(src.tolist(), dst.tolist(), act.tolist()):
        pairs[k].append((a, b))
    if dynamic:  # what an action's graph has that the one below lacks
        opened = [pairs[0]] + [sorted(set(pairs[k]) - set(pairs[k - 1])) for k in range(1, m + 1)]
    else:
        opened = pairs
    levels = tuple(Level(action=k, angle=actions[k]["angle_deg"], lo=windows[k, 0], hi=windows[k, 1],
                         opened=tuple(opened[k]), hazards=hazards[k]) for k in range(1, m + 1))
    class_id = np.full((m + 1, n), -1, dtype=np.int64)
    for k, classes in enumerate(level_classes(doc)):
        for c in classes:
            class_id[k, c] = min(c)
    recurrent = class_id >= 0

    best = doc.get("recommended")  # chosen in analyzer/recommend.py only
    reason = best["reason"] if best is not None else "no strategy"
    steps, final = (), ()
    if best is not None:
        adj = adjacency(n, src, dst, act)
        belief = tuple(doc["initial"])
        out = []
        odds = best.get("steps") or [None] * len(best["strategy"])
        robust = best.get("robust_window_deg")
        for i, (k, st) in enumerate(zip(best["strategy"], odds)):
            if dynamic:  # each action has its own graph
                belief = dynamic_wobble(doc["wobbles"][k], recurrent[k], stable, belief)
            else:
                belief = wobble(adj, recurrent, stable, belief, k)
            out.append(Step(number=i + 1, action=k, tilt=best["tilts_deg"][i], lo=best["windows_deg"][i][0],
                            hi=best["windows_deg"][i][1], after=belief,
                            repetitions=None if st is None else st["repetitions"],
                            distribution=None if st is None else tuple(tuple(x) for x in st["distribution"]),
                            expected_wobbles=None if st is None else st["expected_wobbles"], odds=st is not None,
                            robust=None if robust is None or robust[i] is None else tuple(robust[i]),
                            has_robust=robust is not None))
        steps, final = tuple(out), tuple(best["faces"])
    used = [k for k in (best or {}).get("strategy", [])] if dynamic else []
    return PartView(doc=doc, row=row, faces=faces, stable=stable, levels=levels, windows=windows,
                    recurrent=recurrent, class_id=class_id, order=class_order(class_id, used), best=best,
                    best_reason=reason, steps=steps, final=final, edges=(src, dst, act))


def load_part(out_dir, row: Row) -> PartView:
    """Read and prepare the document a summary row points to."""
    doc = json.loads((Path(out_dir) / row.json).read_text(encoding="utf-8"))
    return part_view(doc, row)
