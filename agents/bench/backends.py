"""Execution backends of ``vs-gym evaluate|compare|leaderboard|sweep``: ``local`` (in this process, the default, no
Ray needed) and ``ray`` (Ray tasks on a local Ray, ``ray.init(num_cpus=N)``, or on an existing cluster with
``--address auto|HOST:PORT``; ``pip install -e '.[distributed]'``).

Evaluation work is a list of *cells* (suite, policy); with Ray each cell is split into at most ``workers`` chunks
of consecutive episodes, every chunk one task (a fresh env and policy, as :func:`agents.bench.episodes.run_episodes`),
and the records are put back in episode order: the results are those of ``--backend local`` up to the measured
timing fields. Every Ray worker pins torch, OpenMP and MKL to one thread, so step times stay honest.

A Ray task whose worker is lost (the process died, its node went away) is retried up to :data:`MAX_RETRIES` times;
a task that raises is not retried (a real failure). When tasks still fail, on either backend, the others run to
the end and :class:`TasksFailed` carries their results and names the failed ones, one line each.
"""

from __future__ import annotations

# Lazy (inside the functions that need them; python3 -X importtime on top of `import agents.cli`): ray (~0.46 s), only
# for --backend ray. Every vs-gym command imports this module at start-up.
import contextlib
import logging
import os
import socket
import tempfile
import time
from collections import Counter
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from agents import set_torch_threads
from agents.bench.episodes import evaluate_policy, make_result, run_episodes

BACKENDS = ("local", "ray")
#: seconds to wait for a TCP connection to a Ray cluster's address before calling it unreachable
CONNECT_TIMEOUT_S = 3.0
#: environment of every Ray worker process: one thread for OpenMP/MKL/OpenBLAS (torch reads them at import)
WORKER_ENV = {"OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}
#: how often Ray runs a task again whose worker was lost (system failures only: a task that raises is not retried)
MAX_RETRIES = 2


class TasksFailed(Exception):
    """Some tasks failed (an exception, or a worker lost after :data:`MAX_RETRIES` retries); the others finished.

    ``names``: every task's name, in task order. ``results``: each task's result in that order, None where it
    failed. ``done``: name -> result of the finished tasks, ``failed``: name -> one-line reason, ``errors``: name ->
    the exception (a task's own, or Ray's error for a lost worker), all in task order; ``lost``: the names whose
    worker was lost. ``seconds`` (:func:`evaluate_cells` only): each cell's seconds of work, None where it failed.
    ``str()`` is one line naming the failed tasks."""

    def __init__(self, names: Sequence[str], results: Sequence[Any], failed: dict[str, str],
                 errors: dict[str, BaseException] | None = None, lost: Sequence[str] = (),
                 seconds: Sequence[float | None] | None = None) -> None:
        self.names = list(names)
        self.results = list(results)
        self.failed = {n: failed[n] for n in self.names if n in failed}
        self.done = {n: r for n, r in zip(self.names, self.results) if n not in self.failed}
        self.errors = {n: (errors or {})[n] for n in self.failed if n in (errors or {})}
        self.lost = [n for n in self.names if n in set(lost)]
        self.seconds = None if seconds is None else list(seconds)
        super().__init__(f"{len(self.failed)} of {len(self.names)} tasks failed: "
                         + "; ".join(f"{n}: {r}" for n, r in self.failed.items()))

    def user_error(self) -> BaseException | None:
        """The failure's own user error (a ``ValueError`` or ``OSError`` a task raised, no worker lost, nothing
        finished), which a command reports as it would without a backend; else None."""
        if self.lost or self.done or len(self.errors) != 1:
            return None
        err = next(iter(self.errors.values()))
        return err if isinstance(err, (ValueError, OSError)) else None


#: the longest reason a failed task is named with
REASON_CHARS = 300


def _one_line(text: object) -> str:
    lines = [ln.strip() for ln in str(text).strip().splitlines() if ln.strip()]
    line = lines[0] if lines else ""
    return line if len(line) <= REASON_CHARS else line[:REASON_CHARS - 3] + "..."


def _describe(e: BaseException) -> str:
    msg = _one_line(e)
    return f"{type(e).__name__}: {msg}" if msg else type(e).__name__


def _reason(e: BaseException) -> tuple[str, BaseException, bool]:
    """(one-line reason, the task's own exception or Ray's error, whether the worker was lost) of a failed task."""
    try:
        import ray.exceptions as rx
    except ImportError:  # local backend without Ray
        return _describe(e), e, False
    if isinstance(e, rx.RayTaskError):  # the task raised: its own exception (never retried)
        cause = getattr(e, "cause", None) or e
        return _describe(cause), cause, False
    if isinstance(e, rx.RayError):  # the worker died, its node went away, ...: retried, and lost again
        return f"worker lost, {MAX_RETRIES} retries spent ({type(e).__name__})", e, True
    return _describe(e), e, False


def _unique(names: Sequence[str]) -> list[str]:
    """``names`` with a repeated one suffixed ``#i`` (its task index)."""
    count = Counter(names)
    return [n if count[n] == 1 else f"{n}#{i}" for i, n in enumerate(names)]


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

    import ray

    if ray.is_initialized():
        return False
    env_vars = dict(WORKER_ENV)
    kw: dict[str, Any] = {}
    if spec.address is None:
        root = str(Path(__file__).resolve().parents[2])  # local workers import the driver's packages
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

    set_torch_threads(1)
    if os.path.isdir(cwd):
        os.chdir(cwd)


def _chunk_task(cwd: str, suite: Any, spec: str, indices: list[int], record: bool,
                policy_kwargs: dict[str, Any] | None) -> tuple[list[dict], list[dict], float]:
    """One Ray task: episodes ``indices`` of a cell, and the task's wall clock."""
    _prepare_worker(cwd)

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


def cell_name(c: Cell) -> str:
    """``SUITE:POLICY``, a cell's name in :class:`TasksFailed`."""
    return f"{getattr(c.suite, 'name', c.suite)}:{c.spec}"


def evaluate_cells(cells: Sequence[Cell], backend: BackendSpec | None = None,
                   log: Callable[[str], None] | None = None) -> tuple[list[dict[str, Any]], list[float]]:
    """Results of ``cells`` in order (as :func:`agents.bench.episodes.evaluate_policy`), and each cell's seconds of
    work (local: its wall clock; Ray: the sum of its tasks' wall clocks). A cell that fails (an exception, or a Ray
    worker lost after the retries; Ray: any of its chunks) does not stop the others: :class:`TasksFailed` at the
    end, its tasks the cells (names ``SUITE:POLICY``, ``results`` the cells' results, ``seconds`` theirs)."""

    backend = backend or BackendSpec()
    names = _unique([cell_name(c) for c in cells])
    failed: dict[str, str] = {}
    errors: dict[str, BaseException] = {}
    lost: list[str] = []
    results: list[Any] = []
    secs: list[Any] = []
    if backend.name == "local":
        for name, c in zip(names, cells):
            if log:
                log(f"{c.suite.name}: {c.spec} ...")
            t0 = time.perf_counter()
            try:
                results.append(evaluate_policy(c.suite, c.spec, c.record, c.policy_kwargs))
                secs.append(time.perf_counter() - t0)
            except Exception as e:  # noqa: BLE001  (one cell's failure must not lose the others)
                failed[name], errors[name], _ = _reason(e)
                results.append(None)
                secs.append(None)
                if log:
                    log(f"{name}: failed: {failed[name]}")
    else:
        import ray

        with ray_session(backend) as cpus:
            workers = backend.workers or cpus
            task = ray.remote(num_cpus=1, max_retries=MAX_RETRIES, retry_exceptions=False)(_chunk_task)
            suite_refs: dict[int, Any] = {}
            plan = []
            for c in cells:
                sref = suite_refs.setdefault(id(c.suite), ray.put(c.suite))
                plan.append([(idx, task.remote(os.getcwd(), sref, c.spec, idx, c.record, c.policy_kwargs))
                             for idx in chunks(c.suite.episodes, workers)])
            if log:
                log(f"ray: {len(cells)} cells as {sum(map(len, plan))} tasks on {workers} workers")
            outs = _gather([ref for parts in plan for _, ref in parts])
        for name, c, parts in zip(names, cells, plan):
            got = [outs[ref] for _, ref in parts]
            bad = [(idx, g) for (idx, _), g in zip(parts, got) if isinstance(g, _Failure)]
            if bad:
                idx, first = bad[0]
                span = f"episode {idx[0]}" if len(idx) == 1 else f"episodes {idx[0]}-{idx[-1]}"
                more = f" (and {len(bad) - 1} more of its {len(parts)} chunks)" if len(bad) > 1 else ""
                failed[name], errors[name] = f"{span}: {first.reason}{more}", first.error
                if any(g.lost for _, g in bad):
                    lost.append(name)
                results.append(None)
                secs.append(None)
                if log:
                    log(f"ray: {name}: failed: {failed[name]}")
                continue
            eps = [e for p in got for e in p[0]]
            trajs = [t for p in got for t in p[1]]
            results.append(make_result(c.suite, c.spec, eps, trajs, c.record, c.policy_kwargs))
            secs.append(sum(p[2] for p in got))
    if failed:
        raise TasksFailed(names, results, failed, errors, lost, secs) from next(iter(errors.values()))
    return results, secs


@dataclass(frozen=True)
class _Failure:
    """A Ray task that failed: its one-line reason, the exception, whether its worker was lost."""

    reason: str
    error: BaseException
    lost: bool


def _gather(refs: Sequence[Any], on_each: Callable[[Any, Any], None] | None = None) -> dict[Any, Any]:
    """ref -> its value or a :class:`_Failure`, waiting for every one of ``refs`` (a failure does not stop the
    others); ``on_each(ref, value)`` as each finishes."""
    import ray

    out: dict[Any, Any] = {}
    pending = list(refs)
    while pending:
        done, pending = ray.wait(pending, num_returns=1)
        try:
            out[done[0]] = ray.get(done[0])
        except Exception as e:  # noqa: BLE001  (RayTaskError, WorkerCrashedError, ...: named, the others go on)
            out[done[0]] = _Failure(*_reason(e))
        if on_each:
            on_each(done[0], out[done[0]])
    return out


def run_tasks(fn: Callable[..., Any], args: Sequence[tuple], backend: BackendSpec | None = None,
              num_cpus: Sequence[float] | None = None, on_done: Callable[[int, Any], None] | None = None,
              names: Sequence[str] | None = None, reraise: tuple[type[BaseException], ...] = ()) -> list[Any]:
    """``[fn(*a) for a in args]``, with Ray as parallel tasks (``num_cpus[i]`` CPUs each, default 1; a lost worker
    retried :data:`MAX_RETRIES` times). ``on_done(i, result)`` is called as each finishes. A task that fails (raises,
    or its worker is lost after the retries) does not stop the others: :class:`TasksFailed` at the end, the tasks
    named by ``names`` (default ``FN[i]``). An exception of a ``reraise`` type (e.g. an interrupt) ends the run at
    once, as it is."""
    backend = backend or BackendSpec()
    base = getattr(fn, "__name__", "task")
    names = _unique(list(names) if names is not None else [f"{base}[{i}]" for i in range(len(args))])
    if len(names) != len(args):
        raise ValueError(f"run_tasks: {len(names)} names for {len(args)} tasks")
    failed: dict[str, str] = {}
    errors: dict[str, BaseException] = {}
    lost: list[str] = []
    results: list[Any] = [None] * len(args)
    if backend.name == "local":
        for i, a in enumerate(args):
            try:
                results[i] = fn(*a)
            except reraise:
                raise
            except Exception as e:  # noqa: BLE001  (one task's failure must not lose the others)
                failed[names[i]], errors[names[i]], _ = _reason(e)
                continue
            if on_done:
                on_done(i, results[i])
    else:
        import ray

        with ray_session(backend):
            remote = ray.remote(max_retries=MAX_RETRIES, retry_exceptions=False)(_in_worker(fn))
            cwd = os.getcwd()
            refs = [remote.options(num_cpus=(num_cpus[i] if num_cpus else 1)).remote(cwd, *a)
                    for i, a in enumerate(args)]
            index = {r: i for i, r in enumerate(refs)}

            def each(ref: Any, value: Any) -> None:
                i = index[ref]
                if isinstance(value, _Failure):
                    if reraise and isinstance(value.error, reraise):
                        for r in refs:
                            with contextlib.suppress(Exception):
                                ray.cancel(r)
                        raise value.error
                    failed[names[i]], errors[names[i]] = value.reason, value.error
                    if value.lost:
                        lost.append(names[i])
                    return
                results[i] = value
                if on_done:
                    on_done(i, value)

            _gather(refs, each)
    if failed:
        raise TasksFailed(names, results, failed, errors, lost) from next(iter(errors.values()))
    return results


def _in_worker(fn: Callable[..., Any]) -> Callable[..., Any]:
    """``fn(*a)`` as ``wrapper(cwd, *a)``, after :func:`_prepare_worker`."""
    def wrapper(cwd: str, *a: Any) -> Any:
        _prepare_worker(cwd)
        return fn(*a)

    wrapper.__name__ = wrapper.__qualname__ = getattr(fn, "__name__", "task")  # Ray's task name (no __wrapped__:
    # Ray would check the arguments against fn's signature)

    return wrapper
