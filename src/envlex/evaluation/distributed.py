"""Work spread over a Dask cluster (``--scheduler ADDRESS``, or ``local`` for a LocalCluster).

The work is cut into the same tasks as with ``--jobs``: a growing system's texts are one task,
run in order; the other systems' texts are cut into chunks. What a task needs (the systems,
the prepared texts, the simulator) is pickled once in this process and sent to the cluster;
every task unpickles its own copy, just as every forked worker of ``--jobs`` starts from the
parent's state, so the results (merged by text position) are those of ``--jobs 1``.

A worker needs the envlex package (the same version, with its dependencies and the planner
packages), WordNet where envlex finds it (``NLTK_DATA`` or ``build/nltk_data``), and a
working directory where the relative cache directories resolve (the plan cache,
``[planner] cache_dir``: its own, or a shared one on a common file system, which is safe to
share). The corpus is not needed on the
workers: the texts travel with the tasks. See docs/evaluation.md.
"""

from __future__ import annotations

import contextlib
import pickle
from collections.abc import Callable, Iterator, Sequence
from typing import Any

from envlex.errors import InputError

#: The ``--scheduler`` value that starts a cluster on this machine.
LOCAL = "local"


def _task(blob: bytes, call: Callable[..., Any], args: tuple) -> Any:
    """Run ``call(state, *args)`` on a private copy of the pickled state."""
    return call(pickle.loads(blob), *args)  # cloudpickle writes standard pickles


@contextlib.contextmanager
def client_for(
    scheduler: str, workers: int = 2, *, processes: bool = True
) -> Iterator[Any]:
    """A ``distributed.Client`` of the scheduler at ``scheduler`` (``tcp://host:8786``), or of
    a new LocalCluster with ``workers`` single-threaded workers for ``local``."""
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        raise InputError(
            "--scheduler needs Dask's distributed scheduler: pip install 'dask[distributed]'"
        ) from None
    if scheduler == LOCAL:
        cluster = LocalCluster(
            n_workers=max(1, workers),
            threads_per_worker=1,
            processes=processes,
            dashboard_address=None,
        )
        try:
            with Client(cluster) as client:
                yield client
        finally:
            cluster.close()
        return
    try:
        client = Client(scheduler, timeout="20s")
    except (OSError, TimeoutError) as exc:
        raise InputError(f"--scheduler {scheduler}: cannot reach the scheduler ({exc})") from None
    try:
        yield client
    finally:
        client.close()


def run_tasks(
    client: Any,
    state: Any,
    call: Callable[..., Any],
    tasks: Sequence[tuple],
    on_done: Callable[[tuple, Any], None],
) -> None:
    """Run ``call(copy of state, *task)`` for every task on the cluster; ``on_done(task,
    result)`` in the order they finish (a task's exception is raised here)."""
    import cloudpickle
    from distributed import as_completed

    blob = client.scatter(cloudpickle.dumps(state), broadcast=True)
    futures = {client.submit(_task, blob, call, task, pure=False): task for task in tasks}
    try:
        for fut in as_completed(list(futures)):
            on_done(futures[fut], fut.result())
    except BaseException:
        client.cancel(list(futures))
        raise


def cluster_workers(client: Any) -> int:
    """How many tasks the cluster runs at once (its worker threads)."""
    info = client.scheduler_info()
    return max(1, sum(int(w.get("nthreads", 1)) for w in info.get("workers", {}).values()))
