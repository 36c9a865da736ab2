"""Execution backends of ``vs-gym evaluate|compare|leaderboard|sweep``: ``local`` (in this process, the default, no
Ray needed) and ``ray`` (Ray tasks on a local Ray, ``ray.init(num_cpus=N)``, or on an existing cluster with
``--address auto|HOST:PORT``; ``pip install -e '.[distributed]'``).

Evaluation work is a list of *cells* (suite, policy); with Ray each cell is split into at most ``workers`` chunks
of consecutive episodes, every chunk one task (a fresh env and policy, as :func:`agents.evaluate.run_episodes`),
and the records are put back in episode order: the results are those of ``--backend local`` up to the measured
timing fields. Every Ray worker pins torch, OpenMP and MKL to one thread, so step times stay honest.
"""

from __future__ import annotations

import contextlib
import os
import socket
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

BACKENDS = ("local", "ray")
#: seconds to wait for a TCP connection to a Ray cluster's address before calling it unreachable
CONNECT_TIMEOUT_S = 3.0
#: environment of every Ray worker process: one thread for OpenMP/MKL/OpenBLAS (torch reads them at import)
WORKER_ENV = {"OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}


@dataclass(frozen=True)
class BackendSpec:
    """A validated ``--backend/--workers/--address`` triple (``workers`` None: Ray's CPUs)."""

    name: str = "local"
    workers: int | None = None
    address: str | None = None


def check_backend(name: str = "local", workers: int | None = None, address: str | None = None) -> BackendSpec:
    """ValueError for an unknown backend, a non-positive ``workers``, ``--workers``/``--address`` without
    ``--backend ray`` an unreachable ``--address`` or (``ray``) no Ray installed."""
    if name not in BACKENDS:
        raise ValueError(f"unknown --backend {name!r}; one of {list(BACKENDS)}")
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
        raise ValueError(f"--workers must be a positive integer, got {workers!r}")
    if name != "ray" and (address is not None or workers is not None):
        raise ValueError(f"--{'address' if address is not None else 'workers'} needs --backend ray")
    if name == "ray":
        try:
            import ray  # noqa: F401
        except ImportError as e:
            raise ValueError(f"--backend ray needs Ray: pip install -e '.[distributed]' ({e})") from e
    if address is not None:
        resolve_address(address)  # an unreachable cluster is an error now, not after minutes of ray.init retries
    return BackendSpec(name, workers, address)


def add_backend_arguments(p: Any, what: str = "episodes") -> None:
    """``--backend``, ``--workers``, ``--address`` of an argparse parser."""
    p.add_argument("--backend", default="local", help=f"local (default) or ray: {what} as Ray tasks")
    p.add_argument("--workers", type=int, default=None, help="Ray workers (default: the CPUs; local Ray: num_cpus)")
    p.add_argument("--address", default=None, help="existing Ray cluster: auto or HOST:PORT (default: a local Ray)")


def backend_of(a: Any) -> BackendSpec:
    """The :class:`BackendSpec` of parsed arguments (missing attributes: local)."""
    return check_backend(getattr(a, "backend", "local"), getattr(a, "workers", None), getattr(a, "address", None))


# ---------------------------------------------------------------------------------------------- Ray
def _ray_current_cluster() -> str | None:
    """The address of the newest Ray started on this machine with ``ray start`` (what ``address='auto'`` finds)."""
    env = os.environ.get("RAY_ADDRESS")
    if env and env != "auto":
        return env
    import tempfile

    for base in {os.environ.get("RAY_TMPDIR") or "", tempfile.gettempdir(), "/tmp"}:
        f = Path(base or "/tmp") / "ray" / "ray_current_cluster"
        if f.is_file():
            text = f.read_text().strip()
            if text:
                return text
    return None


def resolve_address(address: str, timeout: float = CONNECT_TIMEOUT_S) -> str:
    """``auto`` -> the running cluster's ``HOST:PORT``; check that the address accepts a TCP connection within
    ``timeout`` seconds (``ray.init`` itself retries for minutes). ValueError with the reason otherwise."""
    addr = address
    if address == "auto":
        found = _ray_current_cluster()
        if found is None:
            raise ValueError("--address auto: no running Ray cluster on this machine (start one with "
                             "`ray start --head`, or give --address HOST:PORT)")
        addr = found
    hostport = addr.split("://", 1)[-1]
    host, sep, port = hostport.rpartition(":")
    if not sep or not host or not port.isdigit():
        raise ValueError(f"--address {address!r} must be auto or HOST:PORT (e.g. 10.0.0.1:6379)")
    try:
        with socket.create_connection((host.strip("[]"), int(port)), timeout=timeout):
            pass
    except OSError as e:
        raise ValueError(f"--address {address!r}: cannot reach a Ray cluster at {host}:{port} within {timeout:g} s "
                         f"({e}); is `ray start --head` running there?") from e
    return addr


def init_ray(spec: BackendSpec) -> bool:
    """``ray.init`` for ``spec`` (a local Ray of ``workers`` CPUs whose workers import this checkout, or the cluster
    at ``spec.address``); every worker gets :data:`WORKER_ENV`. False when Ray was already initialised here."""
    import logging

    import ray

    if ray.is_initialized():
        return False
    env_vars = dict(WORKER_ENV)
    kw: dict[str, Any] = {}
    if spec.address is None:
        root = str(Path(__file__).resolve().parent.parent)  # local workers import the driver's packages
        env_vars["PYTHONPATH"] = os.pathsep.join(p for p in (root, os.environ.get("PYTHONPATH", "")) if p)
        kw["num_cpus"] = spec.workers or os.cpu_count() or 1
        kw["include_dashboard"] = False
    else:
        kw["address"] = resolve_address(spec.address)
    ray.init(runtime_env={"env_vars": env_vars}, logging_level=logging.WARNING, log_to_driver=False, **kw)
    return True


@contextlib.contextmanager
def ray_session(spec: BackendSpec) -> Iterator[int]:
    """Connect to (or start) Ray for ``spec``; yields the CPUs available. A Ray already initialised in this process
    (e.g. a test fixture) is reused and left running; one started here is shut down at the end."""
    import ray

    started = init_ray(spec)
    try:
        yield int(ray.cluster_resources().get("CPU", 1))
    finally:
        if started:
            ray.shutdown()


def _prepare_worker(cwd: str) -> None:
    """One thread for torch/OpenMP/MKL, and the driver's working directory (relative ``PATH.zip`` policies and
    output folders), where this machine has it."""
    for k, v in WORKER_ENV.items():
        os.environ[k] = v
    from agents import set_torch_threads

    set_torch_threads(1)
    if os.path.isdir(cwd):
        os.chdir(cwd)


def _chunk_task(cwd: str, suite: Any, spec: str, indices: list[int], record: bool,
                policy_kwargs: dict[str, Any] | None) -> tuple[list[dict], list[dict], float]:
    """One Ray task: episodes ``indices`` of a cell, and the task's wall clock."""
    _prepare_worker(cwd)
    from agents.evaluate import run_episodes

    t0 = time.perf_counter()
    eps, trajs = run_episodes(suite, spec, indices, record, policy_kwargs)
    return eps, trajs, time.perf_counter() - t0


def chunks(n: int, k: int) -> list[list[int]]:
    """``range(n)`` cut into at most ``k`` consecutive chunks of near-equal size."""
    k = max(1, min(k, n))
    size, extra = divmod(n, k)
    out, i = [], 0
    for j in range(k):
        m = size + (j < extra)
        out.append(list(range(i, i + m)))
        i += m
    return [c for c in out if c]


@dataclass(frozen=True)
class Cell:
    """One (suite, policy) evaluation."""

    suite: Any
    spec: str
    record: bool = False
    policy_kwargs: dict[str, Any] | None = None


def evaluate_cells(cells: Sequence[Cell], backend: BackendSpec | None = None,
                   log: Callable[[str], None] | None = None) -> tuple[list[dict[str, Any]], list[float]]:
    """Results of ``cells`` in order (as :func:`agents.evaluate.evaluate_policy`), and each cell's seconds of
    work (local: its wall clock; Ray: the sum of its tasks' wall clocks)."""
    from agents.evaluate import evaluate_policy, make_result

    backend = backend or BackendSpec()
    if backend.name == "local":
        results, secs = [], []
        for c in cells:
            if log:
                log(f"{c.suite.name}: {c.spec} ...")
            t0 = time.perf_counter()
            results.append(evaluate_policy(c.suite, c.spec, c.record, c.policy_kwargs))
            secs.append(time.perf_counter() - t0)
        return results, secs
    import ray

    with ray_session(backend) as cpus:
        workers = backend.workers or cpus
        task = ray.remote(num_cpus=1, max_retries=0)(_chunk_task)
        suite_refs: dict[int, Any] = {}
        plan = []
        for c in cells:
            sref = suite_refs.setdefault(id(c.suite), ray.put(c.suite))
            plan.append([task.remote(os.getcwd(), sref, c.spec, idx, c.record, c.policy_kwargs)
                         for idx in chunks(c.suite.episodes, workers)])
        if log:
            log(f"ray: {len(cells)} cells as {sum(map(len, plan))} tasks on {workers} workers")
        outs = [ray.get(refs) for refs in plan]
    results, secs = [], []
    for c, parts in zip(cells, outs):
        eps = [e for p in parts for e in p[0]]
        trajs = [t for p in parts for t in p[1]]
        results.append(make_result(c.suite, c.spec, eps, trajs, c.record, c.policy_kwargs))
        secs.append(sum(p[2] for p in parts))
    return results, secs


def run_tasks(fn: Callable[..., Any], args: Sequence[tuple], backend: BackendSpec | None = None,
              num_cpus: Sequence[float] | None = None, on_done: Callable[[int, Any], None] | None = None
              ) -> list[Any]:
    """``[fn(*a) for a in args]``, with Ray as parallel tasks (``num_cpus[i]`` CPUs each, default 1); ``fn`` must
    not raise (return the error instead). ``on_done(i, result)`` is called as each finishes."""
    backend = backend or BackendSpec()
    if backend.name == "local":
        out = []
        for i, a in enumerate(args):
            out.append(fn(*a))
            if on_done:
                on_done(i, out[-1])
        return out
    import ray

    with ray_session(backend):
        remote = ray.remote(max_retries=0)(_in_worker(fn))
        cwd = os.getcwd()
        refs = [remote.options(num_cpus=(num_cpus[i] if num_cpus else 1)).remote(cwd, *a)
                for i, a in enumerate(args)]
        index = {r: i for i, r in enumerate(refs)}
        results: list[Any] = [None] * len(refs)
        pending = list(refs)
        while pending:
            done, pending = ray.wait(pending, num_returns=1)
            i = index[done[0]]
            results[i] = ray.get(done[0])
            if on_done:
                on_done(i, results[i])
        return results


def _in_worker(fn: Callable[..., Any]) -> Callable[..., Any]:
    """``fn(*a)`` as ``wrapper(cwd, *a)``, after :func:`_prepare_worker`."""
    def wrapper(cwd: str, *a: Any) -> Any:
        _prepare_worker(cwd)
        return fn(*a)

    wrapper.__name__ = wrapper.__qualname__ = getattr(fn, "__name__", "task")  # Ray's task name (no __wrapped__:
    # Ray would check the arguments against fn's signature)

    return wrapper
