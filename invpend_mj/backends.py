"""Where a sweep's runs go: this machine's threads (``mujoco.batch``, the default) or a Dask cluster.

A backend classifies initial states: it takes the rows of one batch (a plant per row, the law, the initial states,
the duration and the certificates of invpend_mj.certify, or None for the brute force) and returns which rows are
brought back (``roa.classify``, the unit of work). The local backend makes it one ``mujoco.batch`` call on every
thread; the Dask backend cuts the rows into shards, each a ``mujoco.batch`` call on one single-threaded worker,
and puts the answers back in order. A simulation's answer does not depend on the batch it runs in nor on the
thread count (``mujoco.batch`` is deterministic), so a cluster's answer equals the local one bit for bit.

``--cluster local:N`` starts a LocalCluster of N single-threaded worker processes on this machine;
``--scheduler tcp://HOST:PORT`` joins a running cluster (docs/cluster.md). Dask is the optional extra
``pip install ".[cluster]"``; without it those two flags say so in one line.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable

import numpy as np

from .errors import InputError

SHARD_ROWS = 64
"""Fewest rows of a Dask shard: a shard's fixed cost (scheduling, transfers) stays small beside its runs."""
CONNECT_TIMEOUT_S = 4.0
"""How long joining a scheduler may take before it is reported unreachable."""
INSTALL = 'the cluster backends need Dask: pip install "invpend-mj[cluster]" (or ".[cluster]" in the repository)'

Classify = Callable[..., np.ndarray]


class Local:
    """This machine's threads: one ``mujoco.batch`` call per batch of rows."""

    name = "local"

    def classify(
        self, work: Classify, plants: list, law, x0: np.ndarray, duration: float, certificates, progress=None
    ) -> np.ndarray:
        return work(plants, law, x0, duration, certificates, progress=progress)

    def close(self) -> None:
        pass


LOCAL = Local()


class Dask:
    """A Dask cluster: the rows in shards, one ``mujoco.batch`` call each on a single-threaded worker."""

    def __init__(self, client, cluster=None) -> None:
        self.client, self.cluster = client, cluster
        self.name = f"dask {client.scheduler.address}"

    def classify(
        self, work: Classify, plants: list, law, x0: np.ndarray, duration: float, certificates, progress=None
    ) -> np.ndarray:
        """Run the rows in shards on the workers (one thread each) and return their answers in order; ``progress``
        hears each finished shard."""
        workers = max(1, len(self.client.scheduler_info()["workers"]))
        n = len(x0)
        size = max(SHARD_ROWS, math.ceil(n / (4 * workers)))  # about four shards a worker, to even out their ends
        futures = []
        for start in range(0, n, size):
            rows = slice(start, min(n, start + size))
            futures.append(
                self.client.submit(
                    work,
                    plants[rows] if len(plants) > 1 else plants,
                    law,
                    x0[rows],
                    duration,
                    None if certificates is None else certificates[rows],
                    nthread=1,
                    pure=False,
                )
            )
        if progress is not None:
            from dask.distributed import as_completed

            for done, _ in enumerate(as_completed(futures), 1):
                progress(done / len(futures))
        return np.concatenate(self.client.gather(futures))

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
