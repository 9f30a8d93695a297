"""A catalog run: every part analysed in parallel, cached, isolated and time-limited.

The run's steps, each in its own module:

* the results folder (``analyzer.outdir``): refused if it is not one, locked, cleaned of
  a killed run's temporary files, and at the end cleared of what this run did not write;
* each part's file checked and hashed without hanging or reading too much
  (``analyzer.source``), its cache key made, and its row taken from the parts index or its
  outcome from the cache (``analyzer.cache``) when its inputs and the code are unchanged;
* the other parts analysed on a backend (``analyzer.backends``: loky processes or a Dask
  cluster), each in a forked child within the per-part time and memory limits
  (``analyzer.isolation``); the child also serialises its document, flags it and makes its
  summary row (``_finish``), so the run's parent only writes files;
* the summary, the manifest, ``compare.json`` and the reports (``analyzer.results``,
  ``analyzer.compare``, ``analyzer.report``).

Timeouts, memory-limit stops and crashes are not cached (they may be transient or depend
on the limits); deterministic errors are.  The run holds one small record per part
(``PartRun``: its summary row, not its plan document): each document is written to its
part file as it arrives and dropped, so the run's memory does not grow with the catalog,
and a killed run resumes, since each finished part is stored as soon as it arrives.
"""
from __future__ import annotations

import json
import os
import sys
import time
from contextlib import ExitStack, closing
from dataclasses import dataclass, field
from functools import partial
from pathlib import Path

from joblib import effective_n_jobs

from . import __version__
from .analyze import PlanParams, Target, analyze_part
from .backends import DASK_WAIT_S, open_backend, worker_deaths
from .cache import Cache, cache_key, context
from .catalog import MESH_SUFFIXES, Catalog, PartSpec, part_stem
from .errors import AnalyzerError
from .feeder import Feeder
from .fileio import remove_stale, write_atomic
from .isolation import TIME_LIMIT_STOP, anon_bytes, run_isolated
from .meshio import LIMIT_ENV, default_max_triangles
from .outdir import mark, now, output_lock, prepare, remove_leftovers, remove_part_files, remove_reports
from .poses import PoseDeclaration
from .progress import Progress
from .results import finished_part, write_part, write_run_manifest, write_summary
from .serialize import plan_to_dict
from .source import SourceError, current_identity, read_source

#: How many times a run starts its workers again after one of them was killed.
_WORKER_RETRIES = 2


class SourceChanged(Exception):
    """The mesh file changed between hashing and analysis (not cached: retry next run)."""


@dataclass
class RunResult:
    """What a run did (the files in ``out`` hold the results themselves)."""

    out: Path
    catalog: Catalog
    rows: list
    counts: dict
    computed: int
    cached: int
    seconds: float
    manifest: dict
    comparison: dict | None = None
    report: dict | None = None
    report_error: str | None = None
    report_seconds: float = 0.0
    flagged: list = field(default_factory=list)


@dataclass
class PartRun:
    """One part's way through a run: its task and cache key once its file is hashed, and
    its summary row once it is finished."""

    spec: PartSpec
    sha256: str = ""
    task: dict | None = None
    key: str | None = None
    context: str | None = None
    row: dict | None = None


# -- one part, in a child process -----------------------------------------------------

def analyze_task(task: dict) -> dict:
    """The plan document (``plan_to_dict``, without a part name) of one task; runs in the
    forked child, in the catalog folder, so messages name the file as the catalog does.
    With ``task["simulate"]`` the plan is also replayed in MuJoCo (simulate/catalog.py)."""
    start = time.monotonic()
    if task.get("planar"):
        from .planar.part import plan_task
        return plan_task(task)
    target = Target.parse(task["target"], task["target_tol_deg"]) if task["target"] else None
    declared = task["poses"] and PoseDeclaration(same=task["poses"]["same_poses"], marked=task["poses"]["marked_faces"],
                                                 distinct=task["poses"]["distinct_faces"])
    plan = analyze_part(task["file"], com=task["com"], params=PlanParams(**task["params"]),
                        initial=task["initial"], target=target, feeder=Feeder(**task["feeder"]),
                        declared_poses=declared, rigid_assembly=task.get("rigid_assembly", False),
                        inertia=task.get("inertia"))
    doc = plan_to_dict(plan)
    if task.get("simulate"):
        from .simulate.catalog import add_simulation
        add_simulation(doc, plan, task, time.monotonic() - start)
    return doc


def _analysis(analyze, task: dict, finish) -> dict:
    """Body of the forked child: the outcome of ``analyze(task)``, finished by ``finish``."""
    start = time.monotonic()
    os.chdir(task["root"])
    os.environ[LIMIT_ENV] = str(task["max_triangles"])  # the run's limit (part of the key), in this child only
    try:
        outcome = {"status": "ok", "doc": analyze(task), "cacheable": True}
        if current_identity(task["file"]) != tuple(task["identity"]):
            raise SourceChanged(f"{task['file']} changed while the run was reading it; it will be analysed next run")
    except (AnalyzerError, ValueError) as exc:
        outcome = {"status": "error", "error": str(exc), "cacheable": True}
    except SourceChanged as exc:
        outcome = {"status": "error", "error": str(exc), "cacheable": False}
    except MemoryError as exc:  # an allocation the system refused outright
        outcome = {"status": "error", "error": f"out of memory: {exc}", "cacheable": False}
    except Exception as exc:  # a bug or resource exhaustion: report it, do not cache it
        outcome = {"status": "error", "error": f"internal error: {type(exc).__name__}: {exc}", "cacheable": False}
    outcome["seconds"] = time.monotonic() - start
    return finish(outcome)


#: What a part stopped at the time limit under the dynamic model is told (its sweep, not
#: the file, is what takes long: busted.STL's 1,883-face hull takes 555 s of CPU).
DYNAMIC_TIME_HINT = ("; the dynamic model follows every downhill direction of every resting face and takes minutes "
                     "on hulls of many thin facets (README, \"Transition angles\"): raise the limit (--timeout, "
                     "catalog.toml's time_limit_s) or use the physical model (--model physical)")


def _supervised(part_id: str, task: dict, limit_s: float, memory_limit_mb: float, analyze, finish) -> tuple:
    """(part id, outcome) of one part analysed in a forked child: finished by ``finish``
    (it has "text"), or {"status": "error", "error", "seconds"} if the child was stopped,
    died or failed to finish."""
    res = run_isolated(partial(_analysis, analyze, task, finish), limit_s, memory_limit_mb)
    if res["status"] == "ok":
        return part_id, res["value"]
    error = res["error"]
    if error.startswith(TIME_LIMIT_STOP) and task["params"]["model"] == "dynamic":
        error += DYNAMIC_TIME_HINT
    return part_id, {"status": "error", "error": error, "seconds": res["seconds"]}


def _drawings_hint(root: Path) -> str:
    """For a catalog without parts: the 2-D drawings its folder holds, which the folder
    search never picks up (docs/catalog.md: a drawing is a part only as a [[part]] entry
    with planar = true)."""
    from .planar.io import PLANAR_SUFFIXES
    found = sorted(p.relative_to(root).as_posix() for p in root.rglob("*")
                   if p.suffix.lower() in PLANAR_SUFFIXES and p.is_file())[:3]
    return (f"; its drawings ({', '.join(found)}) are parts only as [[part]] entries with planar = true."
            if found else "")


def _finish(spec: PartSpec, sha256: str, outcome: dict) -> dict:
    """A finished analysis' outcome with its cache entry's and part file's texts and its
    summary row made (``results.finished_part``), so the run's parent only writes them."""
    cacheable = outcome.pop("cacheable")
    return {"status": outcome["status"], "error": outcome.get("error"), "seconds": outcome["seconds"],
            "cacheable": cacheable, "cache_text": json.dumps(outcome) if cacheable else None,  # the document's key order
            **finished_part(spec, sha256, outcome, cached=False)}


def _task(catalog: Catalog, spec: PartSpec, sha256: str, identity: tuple, max_triangles: int) -> dict:
    return {"root": str(catalog.root.resolve()), "file": spec.file, "sha256": sha256, "identity": identity,
            "max_triangles": max_triangles, "com": list(spec.com) if spec.com else None, "target": spec.target_text,
            **({"inertia": [list(r) for r in spec.inertia]} if spec.inertia else {}),
            "target_tol_deg": spec.target.get("tol_deg", 5.0) if spec.target else 5.0,
            "initial": list(spec.initial) if spec.initial else None, "params": catalog.params.as_dict(),
            "feeder": catalog.feeder.as_dict(),
            "poses": spec.declared_poses.as_dict() if spec.declared_poses else None,
            **({"rigid_assembly": True} if spec.rigid_assembly else {}),
            **({"planar": True, "section": spec.section} if spec.planar else {})}


# -- the run --------------------------------------------------------------------------

class _Run:
    """One run's state: the results folder, its cache and index, one PartRun per part."""

    def __init__(self, catalog: Catalog, out: Path, cache: Cache, max_triangles: int, log, simulate: dict | None):
        self.catalog, self.out, self.cache, self.max_triangles, self.log = catalog, out, cache, max_triangles, log
        self.simulate = simulate  # the replay settings of --simulate, or None
        self.parts = [PartRun(spec) for spec in catalog.parts]
        self.index = {}  # the parts index this run writes
        self.cached = 0

    def keep(self, pr: PartRun, done: dict, indexed: bool) -> None:
        """Write a finished part's file; keep only its summary row (and index entry)."""
        write_part(self.out, pr.spec.id, done["text"])
        pr.row = done["row"]
        if indexed:
            self.index[pr.spec.id] = {"context": pr.context, "row": pr.row, "text_sha256": done["text_sha256"]}

    def record(self, pr: PartRun, outcome: dict, cached: bool, indexed: bool) -> None:
        self.keep(pr, finished_part(pr.spec, pr.sha256, outcome, cached), indexed)

    def look_up(self, pr: PartRun) -> None:
        """Check and hash the part's file and make its task; take its row from the index or
        its outcome from the cache if they have it (else it is left to analyse)."""
        failed = pr.spec.error
        if failed is None:
            try:
                src = read_source(self.catalog.root / pr.spec.file, pr.spec.file, self.max_triangles,
                                  self.catalog.time_limit_s)
            except SourceError as exc:
                failed = str(exc)
        if failed is not None:
            self.record(pr, {"status": "error", "error": failed, "seconds": 0.0}, cached=False, indexed=False)
            return
        pr.sha256 = src.sha256
        pr.task = _task(self.catalog, pr.spec, src.sha256, src.identity, self.max_triangles)
        if self.simulate is not None:
            pr.task["simulate"] = self.simulate
            pr.task["gif"] = str((self.out / "parts" / f"{part_stem(pr.spec.id)}.gif").resolve())
        pr.key = cache_key(pr.task)
        pr.context = context(pr.key, pr.spec.id, pr.spec.file, pr.spec.notes)
        reused = self.cache.reuse(self.out, pr.spec.id, pr.context)
        if reused is not None:
            pr.row, self.index[pr.spec.id] = reused
            self.cached += 1
        elif (hit := self.cache.get(pr.key)) is not None:
            self.record(pr, hit, cached=True, indexed=True)
            self.cached += 1

    def analyse(self, todo: list, parallel, backend: str, analyze, bar: Progress) -> None:
        """Analyse the parts of ``todo`` on ``parallel``, storing each as it arrives; the
        parts of a worker that died run again, at most _WORKER_RETRIES more times."""
        pending = {pr.spec.id: pr for pr in todo}
        limits = (self.catalog.time_limit_s, self.catalog.memory_limit_mb)
        for attempt in range(_WORKER_RETRIES + 1):
            if not pending:
                return
            items = [(pid, pr.task, *limits, analyze, partial(_finish, pr.spec, pr.sha256))
                     for pid, pr in pending.items()]
            try:
                with closing(parallel(_supervised, items)) as results:
                    for pid, outcome in results:
                        pr = pending.pop(pid)
                        if "text" in outcome:  # finished in the child
                            if outcome["cacheable"]:
                                self.cache.put(pr.key, outcome["cache_text"])
                            self.keep(pr, outcome, indexed=outcome["cacheable"])
                        else:  # stopped, or its process died
                            self.record(pr, outcome, cached=False, indexed=False)
                        bar.part(pid, outcome["error"] if outcome["status"] != "ok" else None, outcome["seconds"])
                return
            except worker_deaths(backend) as exc:
                # A worker itself killed (the analyses run in its children, so not by a
                # part): its parts and those queued are lost; run them again.
                print(f"a worker process died ({type(exc).__name__}); {len(pending)} parts left, "
                      f"{'retrying' if attempt < _WORKER_RETRIES else 'giving up'}", file=self.log, flush=True)
        deaths = _WORKER_RETRIES + 1
        for pid, pr in pending.items():
            outcome = {"status": "error", "seconds": 0.0, "error": f"not analysed: worker processes died {deaths} "
                       f"time{'s' if deaths > 1 else ''} during the run; run again to retry"}
            self.record(pr, outcome, cached=False, indexed=False)
            bar.part(pid, outcome["error"], 0.0)

    def remove_unwritten(self, compare: bool, report: bool) -> None:
        """What this run does not write, removed before what it writes, so that a reader
        never finds the new summary beside an earlier run's files."""
        remove_part_files(self.out, {part_stem(pr.spec.id) for pr in self.parts})
        # Cache entries of failed parts are kept too: the key set is what this run looked up.
        remove_stale(self.cache.entries(), {self.cache.entry(pr.key) for pr in self.parts if pr.key})
        if not compare:
            remove_stale([self.out / "compare.json"], set())
        if not report:
            remove_reports(self.out)


def run_catalog(catalog: Catalog, out, jobs: int = -1, backend: str = "loky", scheduler: str | None = None,
                analyze=analyze_task, progress: bool | None = None, log=None, compare_with=None,
                report=None, force: bool = False, allow_empty: bool = False,
                dask_wait_s: float = DASK_WAIT_S, simulate: str = "none", sim_wobbles: int = 15) -> RunResult:
    """Analyse every part of ``catalog`` into the results folder ``out`` (docs/catalog.md).

    jobs:         worker processes for the loky backend (-1: all cores).
    analyze:      task -> plan document (runs in the forked child; replaceable for tests).
    progress:     force the progress bar on or off (default: on when ``log`` is a terminal).
    log:          stream for progress lines (default sys.stderr).
    compare_with: a previous results folder: the changes go to compare.json and the result,
                  and its cache serves parts this folder's cache does not have.
    report:       out -> dict, run while the folder is still locked (the HTML/PDF reports).
    force:        use ``out`` even if it is a non-empty folder that is not a results folder.
    allow_empty:  a catalog without parts is a run of nothing, not an error.
    dask_wait_s:  how long a Dask run waits for the scheduler and for a worker.
    simulate:     "flagged" or "all": replay those parts' plans in MuJoCo (``sim_wobbles``
                  wobbles per step, seed 0) within the per-part time limit; "none" (default).
    Raises AnalyzerError (one line) when the run cannot do its work: an empty catalog, a
    bad ANALYZER_MAX_TRIANGLES, an unusable results folder, no Dask workers, a write failure.
    """
    from .compare import compare_runs

    out = Path(out)
    log = log or sys.stderr
    previous = Path(compare_with) if compare_with else None
    if previous is not None and not (previous / "summary.csv").is_file():
        raise AnalyzerError(f"--compare {previous}: not a results folder (no summary.csv)")
    if not catalog.parts and not allow_empty:
        raise AnalyzerError(f"{catalog.root}: the catalog has no parts (no {'/'.join(sorted(MESH_SUFFIXES))} file "
                            f"and no [[part]] entry){_drawings_hint(catalog.root) or ': is the share mounted?'} "
                            "Pass --allow-empty to accept an empty catalog")
    max_triangles = default_max_triangles()  # an invalid setting stops the run here, before any work
    t0 = time.monotonic()
    with ExitStack() as workers:
        # The backend first: a Dask cluster without workers stops the run before it touches ``out``.
        parallel = workers.enter_context(open_backend(backend, jobs, scheduler, dask_wait_s))
        prepare(out, force)
        with output_lock(out):
            mark(out)
            started = now()
            (out / "parts").mkdir(exist_ok=True)
            remove_leftovers(out)
            replay = None if simulate == "none" else {"mode": simulate, "wobbles": sim_wobbles, "seed": 0,
                                                      "time_limit_s": catalog.time_limit_s}
            run = _Run(catalog, out, Cache(out / ".cache", previous), max_triangles, log, replay)
            for pr in run.parts:
                run.look_up(pr)
            if backend == "loky" and anon_bytes(os.getpid()) is None:
                print("warning: no /proc here: the per-part memory limit is not enforced", file=log, flush=True)
            if run.cached:
                print(f"{run.cached} of {len(run.parts)} parts unchanged since the last run (cached)", file=log,
                      flush=True)
            todo = [pr for pr in run.parts if pr.row is None]
            bar = Progress(len(todo), log, progress)
            try:
                run.analyse(todo, parallel, backend, analyze, bar)
            finally:
                bar.close()

            run.remove_unwritten(compare=previous is not None, report=report is not None)
            run.cache.write_index(run.index)
            rows = [pr.row for pr in run.parts]
            write_summary(out, rows)
            counts = {"ok": 0, "flagged": 0, "error": 0}
            for r in rows:
                counts["error" if r["status"] == "error" else "flagged" if r["flags"] else "ok"] += 1
            manifest = {
                "analyzer_version": __version__, "started": started, "finished": now(),
                "seconds": round(time.monotonic() - t0, 3),
                "catalog": str(catalog.root), "manifest": str(catalog.manifest) if catalog.manifest else None,
                "units": catalog.units, "params": catalog.params.as_dict(), "feeder": catalog.feeder.as_dict(),
                "time_limit_s": catalog.time_limit_s, "memory_limit_mb": catalog.memory_limit_mb,
                "max_triangles": max_triangles,
                "jobs": effective_n_jobs(jobs) if backend == "loky" else None,
                "backend": backend, "scheduler": scheduler, "counts": counts, "computed": len(todo),
                "cached": run.cached,
                "parts": [{"part": r["part"], "file": r["file"], "sha256": r["sha256"], "status": r["status"],
                           "flags": r["flags"].split(";") if r["flags"] else [], "cached": r["cached"],
                           "seconds": r["seconds"]} for r in rows],
            }
            write_run_manifest(out, manifest)
            result = RunResult(out=out, catalog=catalog, rows=rows, counts=counts, computed=len(todo),
                               cached=run.cached, seconds=manifest["seconds"], manifest=manifest,
                               flagged=[(r["part"], r["flags"]) for r in rows if r["status"] == "ok" and r["flags"]])
            if previous is not None:
                result.comparison = compare_runs(previous, out)
                write_atomic(out / "compare.json", json.dumps(result.comparison, indent=1, ensure_ascii=False) + "\n")
            # The reports render here, not on a Dask cluster: release it (idempotent on exit).
            workers.close()
            if report is not None:
                t_report = time.monotonic()
                try:
                    result.report = report(out)
                except Exception as exc:  # the results are written; say what failed in the report
                    result.report_error = f"{type(exc).__name__}: {exc}"
                result.report_seconds = time.monotonic() - t_report
            return result
