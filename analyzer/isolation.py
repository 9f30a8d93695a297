"""Running one piece of work (a part's analysis, a part's report page) in a forked child
process, within a time and a memory limit.

The child's death cannot take its caller down: a child running past the time limit, or
holding more memory than the memory limit, is killed and reported; a child that kills
itself (segfault, ``os._exit``, the system's out-of-memory killer) is reported dead; an
exception is reported as an internal error.  POSIX only (``os.fork``); the memory limit
needs Linux's /proc.  A child never outlives its parent for long: on Linux it is killed
the moment its parent dies (``PR_SET_PDEATHSIG``), elsewhere it ends itself
``ORPHAN_GRACE_S`` after its time limit.
"""
from __future__ import annotations

import ctypes
import os
import pickle
import select
import signal
import time
from contextlib import closing

#: A child outliving its time limit by this much (its parent gone) kills itself.
ORPHAN_GRACE_S = 10.0

#: How often (seconds) the parent samples its child's memory under a memory limit.
MEMORY_POLL_S = 0.01

_PAGE = os.sysconf("SC_PAGE_SIZE")
_PR_SET_PDEATHSIG = 1

#: File descriptors of the locks this process holds (``analyzer.outdir.output_lock``): a
#: child closes its copies, or a child outliving a killed run would keep the folder locked.
HELD_LOCKS: set = set()


def anon_bytes(pid: int) -> int | None:
    """Anonymous resident memory of process ``pid`` in bytes (resident minus file-backed
    and shared pages, from /proc/PID/statm: constant time), or None where there is no /proc."""
    try:
        with open(f"/proc/{pid}/statm", "rb") as f:
            fields = f.read().split()
    except OSError:
        return None
    return (int(fields[1]) - int(fields[2])) * _PAGE


def _die_with_parent(parent: int) -> None:
    """Ask Linux to kill this process when its parent dies; end now if it already has."""
    try:
        ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, signal.SIGKILL)
    except (OSError, AttributeError):  # not Linux: the orphan timer below still ends it
        pass
    if os.getppid() != parent:
        os._exit(1)


def _child(fn, items: list, limit_s: float, w: int, parent: int, reraise: tuple) -> None:
    """Body of the forked child: ``fn(item)`` for each item, each result sent pickled as a
    length-prefixed frame ({"value"}, {"error"}, or {"raise": an exception of ``reraise``})
    as soon as it is made; exit without cleanup (the parent's atexit handlers and buffers
    are not the child's)."""
    try:
        for fd in HELD_LOCKS:
            os.close(fd)
        for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGALRM):  # the parent's handlers are not ours
            signal.signal(sig, signal.SIG_DFL)
        _die_with_parent(parent)
        with os.fdopen(w, "wb") as pipe:
            for item in items:
                signal.setitimer(signal.ITIMER_REAL, limit_s + ORPHAN_GRACE_S)
                try:
                    data = pickle.dumps({"value": fn(item)}, protocol=pickle.HIGHEST_PROTOCOL)
                except reraise as exc:
                    data = pickle.dumps({"raise": exc})
                except Exception as exc:  # a bug or resource exhaustion: say which
                    data = pickle.dumps({"error": f"internal error: {type(exc).__name__}: {exc}"})
                pipe.write(len(data).to_bytes(8, "little") + data)
                pipe.flush()
    finally:
        os._exit(0)


#: How the error of an item stopped at the time limit begins.
TIME_LIMIT_STOP = "stopped: still running after the per-part time limit"


def run_isolated(fn, limit_s: float, memory_limit_mb: float | None = None, what: str = "analysis") -> dict:
    """``fn()`` in a forked child, within the limits (see ``isolated_map``)."""
    with closing(isolated_map(lambda _: fn(), [None], limit_s, memory_limit_mb, what)) as results:
        return next(results)


def isolated_map(fn, items, limit_s: float, memory_limit_mb: float | None = None, what: str = "analysis",
                 reraise: tuple = ()):
    """``fn(item)`` for each of ``items``, in order, in forked children (one child goes
    through the items until one of them is stopped or kills it, then a new child takes the
    next): each item at most ``limit_s`` seconds.  Yields per item {"status": "ok", "value":
    what fn returned, "seconds"} or {"status": "error", "error": why (stopped at a limit,
    died, raised), "seconds"}, "seconds" being the time waited for it.

    memory_limit_mb: the most memory (MiB) a child may add to what it shares with this
    process at the fork.  Sampled every MEMORY_POLL_S from the child's anonymous resident
    pages, the memory numpy, BLAS threads and qhull really use (an address-space rlimit
    would also count the reserved, untouched arenas of BLAS threads, and makes OpenBLAS
    exit or deadlock in the child when an allocation fails); a child over the limit is
    killed.  An exception in this process while it waits (an interrupt) kills the child.
    what: the work's name in the message of a child that died ("the analysis process died").
    reraise: exception types that are not the item's failure but the caller's (a write
    that failed for want of disk space): raised here as they were raised in the child.
    """
    items = list(items)
    while items:
        done = 0
        for result in _one_child(fn, items, limit_s, memory_limit_mb, what, reraise):
            done += 1
            yield result
        items = items[done:]


def _one_child(fn, items: list, limit_s: float, memory_limit_mb: float | None, what: str, reraise: tuple):
    """Results of a child forked for ``items``, until it finishes them or one fails it."""
    base = anon_bytes(os.getpid()) if memory_limit_mb else None
    budget = memory_limit_mb * 2**20 if base is not None else None
    parent = os.getpid()
    r, w = os.pipe()
    pid = os.fork()
    if pid == 0:
        os.close(r)
        _child(fn, items, limit_s, w, parent, reraise)
    os.close(w)
    reaped = False
    try:
        with os.fdopen(r, "rb", buffering=0) as pipe:
            buffer, peak, start = bytearray(), 0, time.monotonic()
            for _ in items:
                stopped, frame = None, None
                while frame is None:
                    if len(buffer) >= 8 and len(buffer) >= (n := 8 + int.from_bytes(buffer[:8], "little")):
                        frame = bytes(buffer[8:n])
                        del buffer[:n]
                        break
                    remaining = start + limit_s - time.monotonic()
                    if remaining <= 0:
                        stopped = f"{TIME_LIMIT_STOP} of {limit_s:g} s"
                        break
                    wait = remaining if budget is None else min(remaining, MEMORY_POLL_S)
                    ready = select.select([pipe], [], [], wait)[0]
                    if budget is not None:
                        peak = max(peak, (anon_bytes(pid) or base) - base)
                        if peak > budget:
                            stopped = (f"stopped: used more than the per-part memory limit of {memory_limit_mb:g} MiB "
                                       f"(at least {peak / 2**20:.0f} MiB)")
                            break
                    if ready:
                        chunk = pipe.read(1 << 20)
                        if not chunk:
                            break  # the child ended without finishing this item
                        buffer += chunk
                seconds = time.monotonic() - start
                start = time.monotonic()
                if frame is not None:
                    message = pickle.loads(frame)
                    if "raise" in message:
                        raise message["raise"]
                    if "error" in message:
                        yield {"status": "error", "error": message["error"], "seconds": seconds}
                    else:
                        yield {"status": "ok", "value": message["value"], "seconds": seconds}
                    continue
                if stopped:
                    os.kill(pid, signal.SIGKILL)
                    yield {"status": "error", "error": stopped, "seconds": seconds}
                    return
                _, status = os.waitpid(pid, 0)
                reaped = True
                code = os.waitstatus_to_exitcode(status)
                how = f"killed by signal {_signal_name(-code)}" if code < 0 else f"exit code {code}"
                if code == -signal.SIGKILL:
                    how += ", e.g. by the system's out-of-memory killer"
                yield {"status": "error", "error": f"the {what} process died ({how}) before giving a result",
                       "seconds": seconds}
                return
    finally:
        if not reaped:
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            os.waitpid(pid, 0)


def _signal_name(number: int) -> str:
    try:
        return signal.Signals(number).name
    except ValueError:
        return str(number)
