"""Where a sweep's runs go: this machine's threads (``mujoco.batch``, the default) or a Dask cluster.

A backend runs a sweep's shards: each a task of rows (``roa.classify``: which initial states are brought back;
``grid.run_shard``: the summaries of a grid's points), a ``mujoco.batch`` call. The local backend runs them one
after another on every thread of this machine; the Dask backend sends each to a single-threaded worker and hands
the answers back as they come (``map``), the caller putting them in order. A simulation's answer does not depend
on the batch it runs in nor on the thread count (``mujoco.batch`` is deterministic), so a cluster's answer equals
the local one bit for bit.

``--cluster local:N`` starts a LocalCluster of N single-threaded worker processes on this machine;
``--scheduler tcp://HOST:PORT`` joins a running cluster (docs/cluster.md). Dask is the optional extra
``pip install ".[cluster]"``; without it those two flags say so in one line.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable

from invpend_mj.errors import InputError

SHARD_ROWS = 64
"""Fewest rows of a Dask shard: a shard's fixed cost (scheduling, transfers) stays small beside its runs."""
CONNECT_TIMEOUT_S = 4.0
"""How long joining a scheduler may take before it is reported unreachable."""
INSTALL = 'the cluster backends need Dask: pip install "invpend-mj[cluster]" (or ".[cluster]" in the repository)'

Work = Callable[..., object]


def shards(n: int, size: int) -> list[slice]:
    """Return rows 0..n-1 cut into consecutive slices of at most ``size`` rows."""
    return [slice(start, min(n, start + size)) for start in range(0, n, size)]


class Local:
    """This machine's threads: each shard a ``mujoco.batch`` call on every thread, one after another."""

    name = "local"

    def shard_size(self, rows: int, most: int | None = None) -> int:
        """Rows of a shard of a batch of ``rows`` (at most ``most``): all of them, one call on every thread."""
        return max(1, min(rows, most or rows))

    def map(self, work: Work, tasks: list[tuple], progress: Callable[[float], None] | None = None):
        """Yield (index, work(*task)) for each task, in order; ``progress`` hears the fraction done within each."""
        for i, task in enumerate(tasks):
            within = None if progress is None else lambda f, i=i: progress((i + f) / len(tasks))
            yield i, work(*task, nthread=None, progress=within)

    def close(self) -> None:
        pass


LOCAL = Local()


class Dask:
    """A Dask cluster: each shard a ``mujoco.batch`` call on a single-threaded worker."""

    def __init__(self, client, cluster=None) -> None:
        self.client, self.cluster = client, cluster
        self.name = f"dask {client.scheduler.address}"

    def shard_size(self, rows: int, most: int | None = None) -> int:
        """Rows of a shard: about four shards a worker, to even out their ends, and at least SHARD_ROWS (at most
        ``most``)."""
        workers = max(1, len(self.client.scheduler_info()["workers"]))
        size = max(SHARD_ROWS, math.ceil(rows / (4 * workers)))
        return max(1, min(size, most or size))

    def map(self, work: Work, tasks: list[tuple], progress: Callable[[float], None] | None = None):
        """Yield (index, work(*task)) for each task as the workers (one thread each) finish them; a task whose
        worker died is run again elsewhere (Dask's scheduler); ``progress`` hears each finished task."""
        from dask.distributed import as_completed

        futures = {self.client.submit(work, *task, nthread=1, pure=False): i for i, task in enumerate(tasks)}
        for done, future in enumerate(as_completed(futures), 1):
            yield futures[future], future.result()
            if progress is not None:
                progress(done / len(tasks))

    def close(self) -> None:
        self.client.close()
        if self.cluster is not None:
            self.cluster.close()


def backend(cluster: str | None, scheduler: str | None) -> Local | Dask:
    """Return the backend of ``--cluster local:N`` or ``--scheduler ADDRESS`` (neither: the local one)."""
    if cluster is None and scheduler is None:
        return LOCAL
    if cluster is not None and scheduler is not None:
        raise InputError("--cluster and --scheduler: give one of them")
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError:
        raise InputError(f"{'--cluster' if cluster else '--scheduler'}: {INSTALL}") from None
    if cluster is not None:
        kind, _, count = cluster.partition(":")
        if kind != "local" or not count.isdigit() or int(count) < 1:
            raise InputError(f"--cluster {cluster}: expected local:N with N >= 1 worker processes")
        local = LocalCluster(
            n_workers=int(count),
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address=None,
            silence_logs=logging.ERROR,
        )
        return Dask(Client(local), local)
    try:
        return Dask(Client(scheduler, timeout=CONNECT_TIMEOUT_S))
    except (OSError, TimeoutError, ValueError) as e:
        raise InputError(f"--scheduler {scheduler}: cannot reach it ({e})") from None
