"""Where batches of independent tasks (E3 episodes) run: local processes or a Ray cluster.

Both executors take a module-level function and a list of picklable tasks and return one
outcome per task, in task order, whatever order they finished in, so a run's results do not
depend on where it ran. A task's own exception ends the run on either executor (a bug must not
hide). On Ray, a task whose worker process dies is retried once; if it dies again, its
outcome is a :class:`TaskFailure`, which the caller records instead of stopping.

Ray is an optional extra (``pip install 'alp3d[cluster]'``), imported only when a
:class:`RayExecutor` first runs something.
"""

from __future__ import annotations

import multiprocessing as mp
import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, Protocol

from alp3d_core.errors import Alp3dError
from alp3d_core.processes import die_with_parent, ignore_interrupts

__all__ = ["EXECUTORS", "Executor", "LocalExecutor", "RayExecutor", "TaskFailure",
           "make_executor", "ray_missing"]

EXECUTORS = ("local", "ray")
Done = Callable[[int, Any], None]  # (task index, outcome), as each task finishes


@dataclass(frozen=True, slots=True)
class TaskFailure:
    """A task that could not complete: its worker died, also on the retry."""

    index: int
    error: str


class Executor(Protocol):
    """Runs ``fn`` on every task; returns the outcomes in task order."""

    name: str

    def run(self, fn: Callable[[Any], Any], tasks: Sequence[Any],
            done: Done | None = None) -> list[Any]:
        """One outcome per task: ``fn(task)``, or a :class:`TaskFailure`."""
        ...

    def describe(self) -> dict[str, Any]:
        """What a results file records about where it ran."""
        ...

    def close(self) -> None:
        """Release what the executor started (a local Ray cluster)."""
        ...


def _init_worker() -> None:
    os.environ.setdefault("MUJOCO_GL", "egl")
    die_with_parent()  # a killed `alp3d e3` leaves no workers behind
    ignore_interrupts()


class LocalExecutor:
    """This machine's processes: serial with one worker, else a spawned pool."""

    name = "local"

    def __init__(self, workers: int = 1, chunksize: int = 1) -> None:
        self.workers, self.chunksize = max(1, int(workers)), max(1, int(chunksize))

    def describe(self) -> dict[str, Any]:
        return {"name": self.name, "workers": self.workers}

    def close(self) -> None:
        """Nothing: each run's pool is gone when the run ends."""

    def run(self, fn: Callable[[Any], Any], tasks: Sequence[Any],
            done: Done | None = None) -> list[Any]:
        out: list[Any] = []
        if self.workers <= 1:
            for i, t in enumerate(tasks):
                out.append(fn(t))
                if done:
                    done(i, out[-1])
            return out
        ctx = mp.get_context("spawn")  # a forked GL context is not safe to use
        with ctx.Pool(self.workers, initializer=_init_worker) as pool:
            for i, r in enumerate(pool.imap(fn, tasks, chunksize=self.chunksize)):
                out.append(r)
                if done:
                    done(i, r)
        return out


def ray_missing() -> str | None:
    """None when Ray can be imported, else the one line that says how to install it."""
    try:
        import ray  # noqa: F401, PLC0415 - the optional extra, only when asked for
    except ImportError:
        return ("--executor ray needs Ray, which is not installed: "
                "pip install 'alp3d[cluster]'")
    return None


class RayExecutor:
    """One Ray task per item on a cluster (``address``; None starts a local one with
    ``num_cpus`` CPUs, default all), each asking for ``cpus``/``gpus`` per task."""

    name = "ray"

    def __init__(self, address: str | None = None, *, cpus: float = 1.0, gpus: float = 0.0,
                 num_cpus: int | None = None) -> None:
        problem = ray_missing()
        if problem is not None:
            raise Alp3dError(problem)
        if cpus <= 0 or gpus < 0:
            raise Alp3dError(f"--cpus-per-episode must be > 0 and --gpus-per-episode >= 0, "
                             f"got {cpus} and {gpus}")
        self.address, self.cpus, self.gpus, self.num_cpus = address, cpus, gpus, num_cpus
        self.retries = 1
        self._started = False  # this executor called ray.init (and shuts it down on close)

    def describe(self) -> dict[str, Any]:
        return {"name": self.name, "address": self.address, "cpus_per_task": self.cpus,
                "gpus_per_task": self.gpus, "retries": self.retries}

    def connect(self) -> Any:
        """Start or reach the cluster (done by :meth:`run`); returns the ``ray`` module."""
        import ray  # noqa: PLC0415 - the optional extra, only when asked for

        if not ray.is_initialized():
            env = {"MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
            try:
                ray.init(address=self.address, num_cpus=None if self.address else self.num_cpus,
                         include_dashboard=False, log_to_driver=False,
                         runtime_env={"env_vars": env}, configure_logging=False)
                self._started = True
            except (ConnectionError, ValueError, RuntimeError) as exc:
                where = self.address or "a local cluster"
                raise Alp3dError(f"could not start or reach Ray at {where}: {exc}") from None
        return ray

    def close(self) -> None:
        """Disconnect (and stop a local cluster this executor started). A second Ctrl-C
        while Ray shuts down is not worth a traceback: it is ignored."""
        if not self._started:
            return
        import ray  # noqa: PLC0415 - the optional extra, imported by connect already

        self._started = False
        try:
            ray.shutdown()
        except KeyboardInterrupt:
            pass

    def run(self, fn: Callable[[Any], Any], tasks: Sequence[Any],
            done: Done | None = None) -> list[Any]:
        ray = self.connect()
        from ray import exceptions as rex  # noqa: PLC0415 - the optional extra

        died = (rex.WorkerCrashedError, rex.NodeDiedError, rex.OutOfMemoryError,
                rex.ActorDiedError, rex.LocalRayletDiedError)
        remote = ray.remote(num_cpus=self.cpus, num_gpus=self.gpus,
                            max_retries=self.retries, retry_exceptions=False)(fn)
        refs = [remote.remote(t) for t in tasks]
        index = {r: i for i, r in enumerate(refs)}
        out: list[Any] = [None] * len(refs)
        pending = list(refs)
        try:
            while pending:
                ready, pending = ray.wait(pending, num_returns=1)
                for ref in ready:
                    i = index[ref]
                    try:
                        out[i] = ray.get(ref)
                    except died as exc:
                        out[i] = TaskFailure(i, f"{type(exc).__name__}: worker died twice "
                                                f"({str(exc).splitlines()[0]})")
                    except rex.RayTaskError as exc:  # the task's own error: as if local
                        raise exc.as_instanceof_cause() from None
                    if done:
                        done(i, out[i])
        except BaseException:
            for ref in pending:  # Ctrl-C or an error: nothing keeps running for nobody
                ray.cancel(ref, force=True)
            raise
        return out


def make_executor(name: str, *, workers: int = 1, chunksize: int = 1,
                  address: str | None = None, cpus: float = 1.0,
                  gpus: float = 0.0) -> Executor:
    """The executor called ``name`` ("local" or "ray")."""
    if name == "local":
        return LocalExecutor(workers, chunksize)
    if name == "ray":
        return RayExecutor(address, cpus=cpus, gpus=gpus,
                           num_cpus=None if address or workers < 1 else workers)
    raise Alp3dError(f"unknown executor {name!r}; choose from {', '.join(EXECUTORS)}")
