"""Where sweep tasks run: Dask's LocalCluster on this machine (worker processes, one thread each, bound to
127.0.0.1, no dashboard), or a running Dask scheduler by its address."""

from __future__ import annotations

import logging
from contextlib import contextmanager

from armtwin.errors import ArmtwinError, InputError

CONNECT_TIMEOUT_S = 10.0


class ClusterUnreachable(ArmtwinError):
    """The Dask scheduler at the given address did not answer."""


@contextmanager
def dask_client(workers: int | None = None, scheduler: str | None = None):
    """A dask.distributed Client, closed (with its LocalCluster) on leaving the block."""
    from dask.distributed import Client, LocalCluster

    if scheduler is not None:
        if workers is not None:
            raise InputError("give --workers (a local cluster) or --scheduler (a running one), not both")
        try:
            client = Client(scheduler, timeout=CONNECT_TIMEOUT_S)
        except (OSError, TimeoutError) as exc:
            raise ClusterUnreachable(f"no Dask scheduler answered at {scheduler} within {CONNECT_TIMEOUT_S:g} s "
                                     f"({exc})") from None
        with client:
            yield client
        return
    workers = 2 if workers is None else workers
    if not isinstance(workers, int) or workers < 1:
        raise InputError(f"--workers must be a whole number >= 1, got {workers!r}")
    with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None, silence_logs=logging.ERROR) as cluster, Client(cluster) as client:
        yield client
