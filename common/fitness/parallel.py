"""A batch of plans scored on several threads: the batch cut into contiguous slices, each slice
scored by the compiled kernel with the GIL released and scratch buffers of its own, writing
only its own rows of the outputs. A plan's scores depend on nothing but the plan and the
mission's tables, so any thread count gives the serial path's results bit for bit."""
from __future__ import annotations

import os
import threading
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor
from itertools import pairwise

import numpy as np

__all__ = ["MIN_PLANS_PER_THREAD", "available_cores", "default_threads", "plan_slices", "run_sliced"]

MIN_PLANS_PER_THREAD = 8
"""A slice smaller than this costs more to hand to a thread (the kernel's arguments are
unboxed on every call: tens of microseconds) than it saves."""

_pools: dict[int, ThreadPoolExecutor] = {}
_pools_lock = threading.Lock()


def available_cores() -> int:
    """The cores this process may run on (its CPU affinity, not the machine's count)."""
    if hasattr(os, "sched_getaffinity"):
        return max(1, len(os.sched_getaffinity(0)))
    return max(1, os.cpu_count() or 1)


def default_threads(local_islands: int = 1) -> int:
    """Evaluation threads per island when `local_islands` islands share this machine's cores:
    the cores this process may use divided among them, at least 1."""
    return max(1, available_cores() // max(1, local_islands))


def plan_slices(n_plans: int, threads: int) -> list[slice]:
    """At most `threads` contiguous slices covering range(n_plans), sizes within one of each
    other, none under MIN_PLANS_PER_THREAD plans unless there is only one."""
    parts = max(1, min(threads, n_plans // MIN_PLANS_PER_THREAD))
    bounds = np.linspace(0, n_plans, parts + 1).round().astype(np.int64)
    return [slice(int(a), int(b)) for a, b in pairwise(bounds)]


def _pool(workers: int) -> ThreadPoolExecutor:
    """One pool per worker count, shared by every island of the process (threads idle between
    batches cost nothing; a pool per call would start threads 300 times a second)."""
    with _pools_lock:
        pool = _pools.get(workers)
        if pool is None:
            pool = _pools[workers] = ThreadPoolExecutor(workers, thread_name_prefix="fitness")
        return pool


def run_sliced(kernel: Callable[..., None], tables: object, per_plan: Sequence[np.ndarray], threads: int) -> None:
    """Call `kernel(tables, *arrays)` on slices of `per_plan` (inputs and outputs alike, each
    with the plans on its leading axis, C-contiguous so that a slice is one too) across
    `threads` threads; the calling thread scores the first slice itself. `kernel` must release
    the GIL (`nogil`) for the threads to overlap."""
    n_plans = per_plan[0].shape[0]
    slices = plan_slices(n_plans, threads)
    if len(slices) == 1:
        kernel(tables, *per_plan)
        return
    pool = _pool(len(slices) - 1)
    pending = [pool.submit(kernel, tables, *(a[s] for a in per_plan)) for s in slices[1:]]
    kernel(tables, *(a[slices[0]] for a in per_plan))
    for future in pending:
        future.result()
