"""The small thread pools the core uses to keep both cores busy.

NumPy releases the GIL inside its array kernels (gathers, products,
``bincount``), so independent whole-array work can run side by side:

- ``map_columns``: the x, y, z columns of one stencil application (or
  other independent pieces of one array job, such as chunks of rows);
- ``beside``: one task next to the caller's (a level's split while its
  stencil is assembled);
- ``in_order``: a queue of tasks run one after the other on one worker (the
  cage's positions carried through each level as it is built).

Every task computes exactly what it would on the calling thread, so results
do not depend on the thread count.  ``set_threads(1)`` runs everything on the
calling thread.
"""

import os
import threading
from concurrent.futures import Future, ThreadPoolExecutor

PARALLEL_MIN_ENTRIES = 200_000     # below this a thread hand-off costs more than it saves
_state = {"threads": min(os.cpu_count() or 1, 4), "columns": None, "beside": None,
          "in_order": None}
_lock = threading.Lock()

if hasattr(os, "register_at_fork"):     # a forked child has no pool threads
    os.register_at_fork(after_in_child=lambda: _state.update(
        columns=None, beside=None, in_order=None))


def set_threads(count):
    """How many threads the core may use (1: everything on the calling thread)."""
    count = max(int(count), 1)
    with _lock:
        if count != _state["threads"]:
            for name in ("columns", "beside", "in_order"):
                if _state[name] is not None:
                    _state[name].shutdown(wait=True)
                    _state[name] = None
        _state["threads"] = count


def threads():
    return _state["threads"]


def _executor(name, workers):
    with _lock:                         # several threads may ask first at once
        if _state[name] is None:
            _state[name] = ThreadPoolExecutor(workers, thread_name_prefix=f"schemes-{name}")
        return _state[name]


def map_columns(function, count, entries):
    """[``function(k)`` for k < count], on the pool when there is work enough
    (``entries``: elements each task handles).  The tasks must not wait for
    other tasks of this pool."""
    if _state["threads"] < 2 or count < 2 or entries * count < PARALLEL_MIN_ENTRIES:
        return [function(k) for k in range(count)]
    executor = _executor("columns", _state["threads"])
    return [future.result() for future in [executor.submit(function, k) for k in range(count)]]


def beside(function, *args, size=0):
    """A Future of ``function(*args)``: on a worker when ``size`` (elements the
    task handles) is large enough, else computed now."""
    if _state["threads"] < 2 or size < PARALLEL_MIN_ENTRIES:
        future = Future()
        future.set_result(function(*args))
        return future
    return _executor("beside", 1).submit(function, *args)


def in_order():
    """The one-worker executor whose tasks run in the order submitted, or None
    with one thread (the caller then runs them itself)."""
    return _executor("in_order", 1) if _state["threads"] >= 2 else None
