"""Timing shared by the bench scripts (run as ``python bench/<script>.py``, so
this folder is on ``sys.path``)."""

import time


def best_of(repeat, run):
    """The fastest of ``repeat`` calls of ``run()``, in milliseconds."""
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        run()
        times.append(time.perf_counter() - start)
    return 1000 * min(times)
