"""The analysis runs its linear algebra on one BLAS thread (analyzer/threads.py) and gives
the caller's settings back."""
from threadpoolctl import threadpool_info, threadpool_limits

import analyzer.analyze
from analyzer import analyze_part
from analyzer.shapes import box


def _blas_threads():
    return [i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas"]


def test_analysis_uses_one_blas_thread_and_restores_the_callers(monkeypatch):
    inside = []
    run = analyzer.analyze._analyze

    def spy(*args):
        inside.append(_blas_threads())
        return run(*args)

    monkeypatch.setattr(analyzer.analyze, "_analyze", spy)
    with threadpool_limits(limits=2, user_api="blas"):
        before = _blas_threads()
        analyze_part(box(3, 2, 1))
        assert _blas_threads() == before
    assert before and all(n == 2 for n in before)
    assert inside and all(n == 1 for n in inside[0])
