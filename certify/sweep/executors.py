"""Where sweep items run: in this process, a local process pool, or a Dask cluster.

An `Executor` maps `run_item` over the items and yields (index, output) as items finish, or
(`map_ordered`) any function over payloads in order, for the pieces of one search; none decides
a verdict (see certify.sweep.assemble; a search's pieces are proposals the kernel re-checks).  `dask` sends each item to a
`dask.distributed` scheduler: the one at `--scheduler ADDRESS` (tcp://host:8786, with
workers started by `dask worker ADDRESS` on machines where certify is installed), or
without an address a `LocalCluster` of `workers` single-threaded worker processes here.
The cluster is reached when the executor is entered, before anything is written.
"""

from __future__ import annotations

import secrets
from collections.abc import Iterator

from certify.sweep.items import Item, run_item

EXECUTORS = ("local", "dask")


class ExecutorError(RuntimeError):
    """The executor could not start (dask missing, no scheduler at the address): a usage error."""


class Executor:
    def __init__(self, kind: str = "local", workers: int = 1, scheduler: str | None = None,
                 connect_seconds: float = 20.0):
        self.kind, self.workers, self.scheduler, self.connect_seconds = kind, max(workers, 1), scheduler, connect_seconds
        self.client = self.cluster = None

    def __enter__(self) -> Executor:
        if self.kind == "dask":
            self._connect()
        return self

    def __exit__(self, *exc) -> None:
        if self.client is not None:
            self.client.close()
        if self.cluster is not None:
            self.cluster.close()
        self.client = self.cluster = None

    def map(self, items: list[Item]) -> Iterator[tuple[int, dict]]:
        if self.kind == "dask":
            yield from self._dask(items)
        elif self.workers == 1 or len(items) <= 1:
            for i, item in enumerate(items):
                yield i, run_item(item)
        else:
            yield from self._pool(items)

    def map_ordered(self, fn, payloads: list) -> list:
        """fn over the payloads, the results in their order: in this process (local, one worker), on a local
        process pool, or on the Dask cluster (pieces of one search: automaton.progress's subtrees)."""
        if self.kind == "dask":
            assert self.client is not None, "enter the executor first"
            token = secrets.token_hex(4)
            futures = self.client.map(fn, payloads, key=[f"certify-piece-{token}-{i}" for i in range(len(payloads))])
            return self.client.gather(futures)
        if self.workers == 1 or len(payloads) <= 1:
            return [fn(p) for p in payloads]
        with _process_pool(min(self.workers, len(payloads)), ["certify.obligations.progress_pieces"]) as pool:
            return list(pool.map(fn, payloads))

    def _pool(self, items: list[Item]) -> Iterator[tuple[int, dict]]:
        from concurrent.futures import as_completed

        with _process_pool(min(self.workers, len(items)), ["certify.pipeline", "certify.sweep.items"]) as pool:
            futures = {pool.submit(run_item, item): i for i, item in enumerate(items)}
            for future in as_completed(futures):
                yield futures[future], _output(future)

    def _connect(self) -> None:
        try:
            from distributed import Client, LocalCluster
        except ImportError:
            raise ExecutorError("--executor dask needs dask.distributed: pip install 'certify[dask]'") from None
        try:
            if self.scheduler:
                self.client = Client(self.scheduler, timeout=f"{self.connect_seconds}s")
            else:
                import dask

                # the workers' statistical profiler samples every thread each 10 ms, which costs the items CPU time
                # and the GIL; a LocalCluster here does without it (a real cluster is configured by its owner)
                with dask.config.set({"distributed.worker.profile.enabled": False}):
                    self.cluster = LocalCluster(n_workers=self.workers, threads_per_worker=1, processes=True,
                                                dashboard_address=None, memory_limit="2GiB")
                self.client = Client(self.cluster)
        except (OSError, TimeoutError, ValueError) as exc:
            self.__exit__()
            raise ExecutorError(f"--scheduler {self.scheduler}: cannot reach a Dask scheduler ({exc})") from None

    def _dask(self, items: list[Item]) -> Iterator[tuple[int, dict]]:
        from distributed import as_completed

        assert self.client is not None, "enter the executor first"
        token = secrets.token_hex(4)  # two sweeps on one scheduler never share a key (nor a cached result)
        futures = self.client.map(run_item, items, key=[f"certify-sweep-{token}-{i}" for i in range(len(items))])
        index = {f.key: i for i, f in enumerate(futures)}
        for future in as_completed(futures):
            yield index[future.key], _output(future)


def _process_pool(workers: int, preload: list[str]):
    """A process pool on a fork server that has imported `preload` once: workers start fast and share no threads
    with this process."""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    context = multiprocessing.get_context("forkserver")
    context.set_forkserver_preload(preload)
    return ProcessPoolExecutor(max_workers=workers, mp_context=context)


def _output(future) -> dict:
    """The item's output, or, when its worker died or raised, an output without results (each obligation is then
    UNKNOWN naming the failure; the other items go on)."""
    try:
        return future.result()
    except Exception as exc:  # noqa: BLE001 - a lost worker (killed, out of memory) is reported per item
        return {"results": [], "certificates": {}, "cpu_seconds": 0.0,
                "error": f"the worker failed ({type(exc).__name__}: {str(exc)[:200]})"}
