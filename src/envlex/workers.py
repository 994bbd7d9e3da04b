"""Forked worker processes (tuning instances, evaluation): what they inherit and must not.

The CLI turns SIGTERM into ``SystemExit`` so the parent can end its planner processes and
write what it has; a pool worker that inherited that handler raises ``SystemExit`` inside
the pool's queue lock when the pool terminates it, and the other workers then wait for that
lock forever (the parent with them). Workers take the default SIGTERM and ignore Ctrl-C,
which the parent handles.
"""

from __future__ import annotations

import os
import signal
from collections.abc import Callable, Iterator, Sequence
from typing import TypeVar

T = TypeVar("T")
R = TypeVar("R")


def cpus() -> int:
    """CPUs this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:
        return os.cpu_count() or 1


def default_jobs() -> int:
    """Worker processes when none are asked for: two where two CPUs are available, else one."""
    return min(2, cpus())


def ordered_map(fn: Callable[[T], R], items: Sequence[T], jobs: int) -> Iterator[R]:
    """``fn`` over ``items``, answers in the items' order: in ``jobs`` forked processes when
    ``jobs > 1`` and there is more than one item (``imap`` keeps the order, so the results do
    not depend on ``jobs``), else in this process. ``fn`` reads what it needs from module state
    set before the call (inherited by the fork); consume the iterator before clearing it."""
    if jobs > 1 and len(items) > 1:
        import multiprocessing as mp

        ctx = mp.get_context("fork")
        with ctx.Pool(min(jobs, len(items)), initializer=pool_worker_init) as pool:
            yield from pool.imap(fn, items)
    else:
        yield from map(fn, items)


def pool_worker_init() -> None:
    """Initializer of every ``multiprocessing.Pool`` envlex starts."""
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
