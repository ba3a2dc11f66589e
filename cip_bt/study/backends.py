"""Where a study's jobs run: here, on worker processes of this machine, or on a Ray cluster.

A :class:`Backend` starts jobs, waits for some of them to finish and hands back their
results; :func:`~cip_bt.study.runner.run_campaign` drives it (which jobs go when, retries,
progress). Three backends:

* :class:`InProcess`: one job after the other in this process (one worker);
* :class:`LocalPool`: forked worker processes of this machine (the default);
* :class:`RayCluster`: Ray tasks, on a local Ray instance or an existing cluster
  (``pip install 'cip-bt[ray]'``; Ray is imported only when this backend starts).

A job whose worker process dies raises :class:`WorkerDied` from :meth:`Backend.result`;
the campaign then runs the job again. Any other error of a job propagates as it is. A
Ray address that does not answer within :data:`RAY_CONNECT_TIMEOUT_S` raises
:class:`~cip_bt.errors.BackendError` before Ray is asked to connect.

Worker processes start with :data:`~cip_bt.study.machine.WORKER_ENV` in their
environment (one BLAS and OpenMP thread), on either backend.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
import socket
from collections import deque
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from types import TracebackType
from typing import Any, Protocol

from cip_bt.errors import BackendError
from cip_bt.study.jobs import Job, run_program
from cip_bt.study.machine import WORKER_ENV, worker_environment
from cip_bt.study.results import ProgramResult

BACKENDS = ("local", "ray")
"""The names ``cip-bt study --backend`` takes."""

Program = Callable[[Any], Any]
"""What runs one item in a worker: :func:`~cip_bt.study.jobs.run_program` (a
:class:`~cip_bt.study.jobs.Job` to a :class:`~cip_bt.study.results.ProgramResult`)
unless told otherwise; the evaluation runs its recordings the same way."""


class WorkerDied(RuntimeError):
    """The process that ran a job ended before the job did (killed, crashed, node lost)."""


class Backend(Protocol):
    """Runs jobs somewhere; a context manager that holds its workers while open.

    Attributes:
        name: ``local`` or ``ray``.
        workers: how many jobs run at once.
    """

    name: str
    workers: int

    def __enter__(self) -> Backend: ...

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        traceback: TracebackType | None,
    ) -> None: ...

    def submit(self, job: Job) -> Any:
        """Start ``job``; returns a handle for :meth:`wait` and :meth:`result`."""
        ...

    def wait(self, running: list[Any]) -> list[Any]:
        """Block until at least one of the ``running`` handles is done; returns those done."""
        ...

    def result(self, handle: Any) -> ProgramResult:
        """The result of a finished job; WorkerDied if its worker process died."""
        ...


class _Call:
    """A job :class:`InProcess` runs when its result is asked for."""

    def __init__(self, program: Program, job: Job) -> None:
        self.program, self.job = program, job


class InProcess:
    """Runs each job in this process, one after the other (one worker)."""

    name = "local"
    workers = 1

    def __init__(self, *, program: Program = run_program) -> None:
        self.program = program

    def __enter__(self) -> InProcess:
        return self

    def __exit__(self, *exc: object) -> None:
        return None

    def submit(self, job: Job) -> _Call:
        """The job, to run in :meth:`result`."""
        return _Call(self.program, job)

    def wait(self, running: list[Any]) -> list[Any]:
        """The first job: it runs when its result is asked for."""
        return running[:1]

    def result(self, handle: _Call) -> ProgramResult:
        """Runs the job here and now."""
        return handle.program(handle.job)


class LocalPool:
    """Worker processes of this machine, forked where the platform can.

    A worker that dies breaks the whole pool: every job running on it is reported as
    :class:`WorkerDied`, and the next job starts a fresh pool.

    Args:
        workers: processes; one per core by default.
        program: what runs a job in a worker.
    """

    name = "local"

    def __init__(self, *, workers: int | None = None, program: Program = run_program) -> None:
        self.workers = workers or os.cpu_count() or 1
        self.program = program
        self._pool: ProcessPoolExecutor | None = None
        self._environment: contextlib.ExitStack | None = None

    def __enter__(self) -> LocalPool:
        self._environment = contextlib.ExitStack()
        self._environment.enter_context(worker_environment())  # workers start with it
        return self

    def __exit__(self, exc_type: object, *exc: object) -> None:
        try:
            self._close(stop=exc_type is not None)
        finally:
            if self._environment is not None:
                self._environment.close()
                self._environment = None

    def _close(self, *, stop: bool = False) -> None:
        """Shut the pool down; ``stop`` ends running jobs at once (an error, Ctrl-C)."""
        if self._pool is None:
            return
        if stop:  # as multiprocessing.Pool's exit did: nobody waits for their results
            for process in list(getattr(self._pool, "_processes", {}).values()):
                process.terminate()
        self._pool.shutdown(wait=True, cancel_futures=True)
        self._pool = None

    def submit(self, job: Job) -> Future:
        """Start ``job`` on a worker process."""
        if self._pool is None:
            # fork where there is one: workers start at once, and scripts need no main
            # guard; the parent holds no PyBullet connection for them to inherit.
            methods = multiprocessing.get_all_start_methods()
            context = multiprocessing.get_context("fork" if "fork" in methods else "spawn")
            self._pool = ProcessPoolExecutor(max_workers=self.workers, mp_context=context)
        return self._pool.submit(self.program, job)

    def wait(self, running: list[Any]) -> list[Any]:
        """The jobs done once at least one is."""
        done, _ = wait(running, return_when=FIRST_COMPLETED)
        return [handle for handle in running if handle in done]

    def result(self, handle: Future) -> ProgramResult:
        """The job's result; WorkerDied (and a fresh pool next) if a worker died."""
        try:
            return handle.result()
        except BrokenProcessPool as exc:
            self._close()
            raise WorkerDied(f"a worker process died ({exc})") from exc


def _ray():
    """The ray module, or an ImportError naming the extra that installs it."""
    try:
        import ray
    except ImportError as exc:
        raise ImportError(
            "the ray backend needs Ray: pip install 'cip-bt[ray]' (or pip install ray)"
        ) from exc
    return ray


def _run(program: Program, job: Job) -> ProgramResult:
    """A Ray task: ``program`` may be any callable (Ray remotes only functions)."""
    return program(job)


RAY_CONNECT_TIMEOUT_S = 10.0
"""How long :class:`RayCluster` waits for a cluster's address to accept a connection
before it gives up with :class:`~cip_bt.errors.BackendError` (Ray itself would retry for
minutes without a word); ``RayCluster(connect_timeout_s=...)`` sets another."""


def probe_address(address: str, *, timeout_s: float) -> None:
    """Refuse a Ray address (``host:port`` or ``ray://host:port``) nothing answers at.

    ``auto``, ``local`` and other addresses without a port are left to Ray.

    Raises:
        BackendError: no TCP connection within ``timeout_s``, naming the address, the
            reason and the time waited.
    """
    where = address.removeprefix("ray://")
    host, sep, port = where.rpartition(":")
    if not sep or not port.isdigit() or not host:
        return
    host = host.strip("[]")
    try:
        with socket.create_connection((host, int(port)), timeout=timeout_s):
            return
    except TimeoutError:
        reason = f"no answer within {timeout_s:g} s"
    except OSError as exc:
        reason = exc.strerror or type(exc).__name__
    raise BackendError(
        f"no Ray cluster answers at {address}: {reason} (waited up to {timeout_s:g} s, "
        "RAY_CONNECT_TIMEOUT_S); start one with 'ray start --head' and give the address "
        "it prints"
    )


class RayCluster:
    """Ray tasks, one CPU each, on a Ray cluster.

    Without ``address`` it joins the Ray instance this process already set up, or the
    cluster named by ``RAY_ADDRESS``, or starts a local one (and stops it when done).
    An address of the form ``host:port`` (or ``ray://host:port``) must accept a
    connection within ``connect_timeout_s``, else :class:`~cip_bt.errors.BackendError`;
    an address that accepts one but is no Ray cluster is Ray's to time out.

    Args:
        address: the cluster to connect to (``ray start --head`` prints it), ``auto``
            for the one running on this machine.
        workers: jobs at once; the cluster's CPUs by default.
        program: what runs a job in a Ray worker.
        connect_timeout_s: how long the address may take to answer
            (:data:`RAY_CONNECT_TIMEOUT_S`).
    """

    name = "ray"

    def __init__(
        self,
        *,
        address: str | None = None,
        workers: int | None = None,
        program: Program = run_program,
        connect_timeout_s: float = RAY_CONNECT_TIMEOUT_S,
    ) -> None:
        self.address = address
        self.workers = workers or 0
        self.program = program
        self.connect_timeout_s = float(connect_timeout_s)
        self._started = False
        self._task: Any = None

    def __enter__(self) -> RayCluster:
        ray = _ray()
        if not ray.is_initialized():
            address = self.address or os.environ.get("RAY_ADDRESS")
            if address:
                probe_address(address, timeout_s=self.connect_timeout_s)
            if self.address is None and not os.environ.get("RAY_ADDRESS"):
                # Ray nices its workers to 15; on a shared machine they would then run
                # only when nothing else wants the cores (the local pool runs at 0)
                ray.init(include_dashboard=False, _system_config={"worker_niceness": 0})
            else:
                ray.init(address=self.address)
            self._started = True
        if not self.workers:
            self.workers = max(1, int(ray.cluster_resources().get("CPU", 1)))
        # no retries inside Ray: the campaign resubmits, and so knows and says which
        # the task's own environment: whoever started the instance, its workers get it
        env = {"env_vars": dict(WORKER_ENV)}
        self._task = ray.remote(num_cpus=1, max_retries=0, runtime_env=env)(_run)
        return self

    def __exit__(self, *exc: object) -> None:
        if self._started:
            _ray().shutdown()
            self._started = False

    def submit(self, job: Job) -> Any:
        """Start ``job`` as a Ray task; its ObjectRef."""
        return self._task.remote(self.program, job)

    def wait(self, running: list[Any]) -> list[Any]:
        """The tasks done once at least one is (``ray.wait``)."""
        done, _ = _ray().wait(running, num_returns=1)
        return done

    def result(self, handle: Any) -> ProgramResult:
        """The task's result; WorkerDied if its worker or node died."""
        ray = _ray()
        lost = (
            ray.exceptions.WorkerCrashedError,
            ray.exceptions.NodeDiedError,
            ray.exceptions.LocalRayletDiedError,
            ray.exceptions.ObjectLostError,
        )
        try:
            return ray.get(handle)
        except lost as exc:
            raise WorkerDied(f"its Ray worker died ({type(exc).__name__})") from exc


def make_backend(
    name: str = "local",
    *,
    workers: int | None = None,
    address: str | None = None,
    program: Program = run_program,
) -> Backend:
    """The backend called ``name`` (one of :data:`BACKENDS`).

    Raises:
        ValueError: an unknown name, or an address for the local backend.
    """
    if name not in BACKENDS:
        raise ValueError(f"unknown backend {name!r}; valid: {', '.join(BACKENDS)}")
    if name == "ray":
        return RayCluster(address=address, workers=workers, program=program)
    if address is not None:
        raise ValueError("an address is for the ray backend; the local one runs here")
    if (workers or os.cpu_count() or 1) == 1:
        return InProcess(program=program)
    return LocalPool(workers=workers, program=program)


def run_all(
    items: Sequence[Any],
    *,
    backend: Backend,
    retries: int,
    order: Sequence[int] | None = None,
    describe: Callable[[Any], str] = str,
    on_done: Callable[[int, Any], None] | None = None,
    on_retry: Callable[[int, int, WorkerDied], None] | None = None,
) -> list[Any]:
    """Run every item on ``backend``; the results in the order of ``items``.

    Items start in ``order`` (their own by default). An item whose worker died runs
    again, first in line, up to ``retries`` times; ``on_retry(index, attempt, error)``
    hears of each, ``on_done(index, result)`` of each finished item.

    Raises:
        RuntimeError: an item's worker died more than ``retries`` times.
    """
    results: dict[int, Any] = {}
    attempts = [0] * len(items)
    queue = deque(range(len(items)) if order is None else order)
    running: dict[Any, int] = {}
    with backend:
        while queue or running:
            while queue and len(running) < backend.workers:
                index = queue.popleft()
                attempts[index] += 1
                running[backend.submit(items[index])] = index
            for handle in backend.wait(list(running)):
                index = running.pop(handle)
                try:
                    results[index] = backend.result(handle)
                except WorkerDied as exc:
                    if attempts[index] > retries:
                        raise RuntimeError(
                            f"{describe(items[index])}: its worker died {attempts[index]} "
                            f"times; giving up ({exc})"
                        ) from exc
                    if on_retry is not None:
                        on_retry(index, attempts[index], exc)
                    queue.appendleft(index)
                    continue
                if on_done is not None:
                    on_done(index, results[index])
    return [results[i] for i in range(len(items))]
