"""One BLAS thread for the planner's linear algebra.

The planner's matrices are small (dense Markov chains up to 400 states, 3 x 3 fits), where a
multi-threaded BLAS only spins: on the project's 2-core machine a 150-state solve took 37 ms
of CPU with OpenBLAS's 2 threads and 0.12 ms with one (docs/performance.md), and each worker
of a catalog run would start threads of its own.  ``one_blas_thread`` limits every BLAS the
process has loaded (numpy's and scipy's OpenBLAS, or MKL) to one thread for the duration of
a call, with threadpoolctl, and restores the settings afterwards: a program that imports the
analyzer keeps its own outside it.  (One thread also makes the sums' order, and so the
results, the same whatever the machine's core count.)
"""
from __future__ import annotations

from threadpoolctl import ThreadpoolController

_controller: ThreadpoolController | None = None


def one_blas_thread():
    """A context manager: BLAS limited to one thread inside it."""
    global _controller
    if _controller is None:  # found once, after the package's imports loaded numpy and scipy
        _controller = ThreadpoolController()
    return _controller.limit(limits=1, user_api="blas")
