"""Batch jobs as Ray tasks: ``run_batch(..., executor=ray_executor(...))`` spreads a batch over a cluster.

Ray (PyPI ``ray``, the ``[ray]`` extra) schedules each job as one task with a resource request:
``cpus_per_job`` CPUs and ``gpus_per_job`` GPUs, so jobs that need a GPU land on GPU nodes
(Ray sets ``CUDA_VISIBLE_DEVICES`` for the task) and CPU-only jobs never hold one. The batch
driver stays the only writer of the manifest: a task returns its outcome to the driver.

Worker processes are kept between tasks (``max_calls=0``; Ray's default for GPU tasks is a fresh
process per task), so the models that stages keep in ``functools.cache``'d loaders, Anny's body
model and Warp's compiled kernels, load once per worker, not once per job.

Outputs: every task writes ``OUT/<name>/`` itself, so ``OUT`` must be one folder that every node
mounts at the same path (a shared file system: NFS, Lustre, a cloud file share). Object storage
(``s3://``) is not supported. A local cluster (no ``address``) shares the driver's disk.

Failures: a task whose worker process or node dies is rerun by Ray up to ``max_retries`` times;
after that its future raises and the batch records the job ``failed`` and goes on. A job's own
exception is not retried (it would fail the same way): it is the job's outcome. When the driver
dies, Ray kills the tasks it submitted (they are not detached), so a resumed batch never races
a leftover task of the killed one.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from concurrent.futures import Executor, Future
from typing import Any

from tailor_warp.errors import InvalidParameterError

__all__ = ["RayExecutor", "ray_executor"]

log = logging.getLogger(__name__)

_INITIALIZED: set[Callable[[], None]] = set()  # initializers already run in this worker process


def ray_executor(address: str | None = None, cpus_per_job: float = 1.0, gpus_per_job: float = 0.0,
                 max_retries: int = 2) -> Callable[[int, Callable[[], None] | None], RayExecutor]:
    """A ``run_batch`` executor factory: ``executor(workers, initializer)`` -> :class:`RayExecutor`.

    ``address`` is ``None`` (start a local cluster for this batch), ``"auto"`` (the cluster this
    machine belongs to) or ``"ray://HOST:PORT"`` / ``"HOST:PORT"`` (a given cluster's head).
    """
    if cpus_per_job < 0 or gpus_per_job < 0 or (cpus_per_job == 0 and gpus_per_job == 0):
        raise InvalidParameterError(
            f"ray resources cpus_per_job={cpus_per_job!r}, gpus_per_job={gpus_per_job!r}: expected non-negative numbers, not both 0"
        )
    if not isinstance(max_retries, int) or max_retries < 0:
        raise InvalidParameterError(f"ray max_retries={max_retries!r}: expected a non-negative integer")

    def make(workers: int, initializer: Callable[[], None] | None) -> RayExecutor:
        return RayExecutor(workers, initializer, address=address, cpus_per_job=cpus_per_job,
                           gpus_per_job=gpus_per_job, max_retries=max_retries)

    return make


class RayExecutor(Executor):
    """A ``concurrent.futures.Executor`` whose ``submit`` runs the call as a Ray task.

    ``workers`` bounds nothing here (the batch keeps that many jobs in flight); a local cluster
    started for the batch gets ``workers * cpus_per_job`` CPUs, so it runs them all at once.
    """

    def __init__(self, workers: int, initializer: Callable[[], None] | None = None, address: str | None = None,
                 cpus_per_job: float = 1.0, gpus_per_job: float = 0.0, max_retries: int = 2) -> None:
        try:
            import ray
        except ImportError:
            raise InvalidParameterError(
                "executor 'ray' needs Ray, which is not installed: install the extra with pip install -e '.[ray]'"
            ) from None
        self._ray = ray
        self._pending: dict[Any, Future] = {}
        self._owns_connection = not ray.is_initialized()
        if self._owns_connection:
            # "local" starts a new cluster even where one runs already (address=None would join it)
            local = {"num_cpus": max(1, round(workers * cpus_per_job))} if address is None else {}
            try:
                ray.init(address=address or "local", include_dashboard=False, log_to_driver=False, **local)
            except ray.exceptions.AuthenticationError as exc:
                raise InvalidParameterError(
                    f"ray address {address!r} refused this driver ({exc}): expected the cluster's token in RAY_AUTH_TOKEN "
                    "or ~/.ray/auth_token (ray get-auth-token on the head prints it)"
                ) from None
            except ConnectionError as exc:
                raise InvalidParameterError(f"ray address {address!r} cannot be reached ({exc}): expected a running cluster") from None
        gpus = ray.cluster_resources().get("GPU", 0.0)
        if gpus_per_job > gpus:
            message = f"ray gpus_per_job={gpus_per_job:g} but the cluster has {gpus:g} GPU(s): no job could start"
            if address is None:  # a local cluster never grows: every job would wait forever
                self.shutdown()
                raise InvalidParameterError(f"{message}: expected --gpus-per-job 0 on a machine without a GPU")
            log.warning("%s until the cluster adds GPU nodes", message)
        self._initializer = initializer
        # Options on ray.remote itself: max_calls cannot be set through .options().
        self._task = ray.remote(num_cpus=cpus_per_job, num_gpus=gpus_per_job, max_calls=0, max_retries=max_retries,
                                retry_exceptions=False)(_call_in_worker)

    def submit(self, fn: Callable[..., Any], /, *args: Any, **kwargs: Any) -> Future:
        """Run ``fn(*args, **kwargs)`` as a task; the future holds its value or Ray's error."""
        ref = self._task.remote(self._initializer, fn, *args, **kwargs)
        future = ref.future()
        self._pending[ref] = future
        future.add_done_callback(lambda _: self._pending.pop(ref, None))
        return future

    def shutdown(self, wait: bool = True, *, cancel_futures: bool = False) -> None:
        """Cancel what is still running when asked, then leave the cluster (a local one stops)."""
        if cancel_futures:
            for ref in list(self._pending):
                self._ray.cancel(ref, force=True)
        if self._owns_connection and self._ray.is_initialized():
            self._ray.shutdown()


def _call_in_worker(initializer: Callable[[], None] | None, fn: Callable[..., Any], *args: Any, **kwargs: Any) -> Any:
    """The task body: the batch's initializer once per worker process, then the job."""
    if initializer is not None and initializer not in _INITIALIZED:
        initializer()
        _INITIALIZED.add(initializer)
    return fn(*args, **kwargs)
