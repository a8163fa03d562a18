"""Where sweep items run: in this process, a local process pool, or a Dask cluster.

Every executor maps `run_item` over the items and yields (index, output) as items finish;
none of them decides a verdict (see certify.sweep.assemble).  `dask` sends each item to a
`dask.distributed` scheduler: the one at `--scheduler ADDRESS` (tcp://host:8786, workers
started with `dask worker ADDRESS` on machines where certify is installed), or without an
address a `LocalCluster` of `workers` single-threaded worker processes on this machine.
"""

from __future__ import annotations

import secrets
from collections.abc import Iterator

from certify.sweep.items import Item, run_item

EXECUTORS = ("local", "dask")


class ExecutorError(RuntimeError):
    """The executor could not start (dask missing, no scheduler at the address): a usage error."""


def run_items(items: list[Item], executor: str = "local", workers: int = 1, scheduler: str | None = None
              ) -> Iterator[tuple[int, dict]]:
    if executor == "dask":
        yield from _dask(items, workers, scheduler)
    elif workers <= 1 or len(items) <= 1:
        for i, item in enumerate(items):
            yield i, run_item(item)
    else:
        yield from _pool(items, workers)


def _pool(items: list[Item], workers: int) -> Iterator[tuple[int, dict]]:
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor, as_completed

    # a fork server that has imported the pipeline once: workers start fast and share no threads with this process
    context = multiprocessing.get_context("forkserver")
    context.set_forkserver_preload(["certify.pipeline", "certify.sweep.items"])
    with ProcessPoolExecutor(max_workers=min(workers, len(items)), mp_context=context) as pool:
        futures = {pool.submit(run_item, item): i for i, item in enumerate(items)}
        for future in as_completed(futures):
            yield futures[future], future.result()


def _dask(items: list[Item], workers: int, scheduler: str | None) -> Iterator[tuple[int, dict]]:
    try:
        from distributed import Client, LocalCluster, as_completed
    except ImportError:
        raise ExecutorError("--executor dask needs dask.distributed: pip install 'certify[dask]'") from None
    cluster = None
    try:
        if scheduler:
            client = Client(scheduler, timeout="20s")
        else:
            cluster = LocalCluster(n_workers=max(workers, 1), threads_per_worker=1, processes=True,
                                   dashboard_address=None, memory_limit="2GiB")
            client = Client(cluster)
    except (OSError, TimeoutError, ValueError) as exc:
        if cluster is not None:
            cluster.close()
        raise ExecutorError(f"--scheduler {scheduler}: cannot reach a Dask scheduler ({exc})") from None
    try:
        token = secrets.token_hex(4)  # two sweeps on one scheduler never share a key (nor a cached result)
        futures = client.map(run_item, items, key=[f"certify-sweep-{token}-{i}" for i in range(len(items))])
        index = {f.key: i for i, f in enumerate(futures)}
        for future in as_completed(futures):
            yield index[future.key], future.result()
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
