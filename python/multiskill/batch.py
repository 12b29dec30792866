"""Many plans at once: :func:`plan_many` on a process pool, on Ray, or in this process.

::

    import multiskill as ms
    jobs = [ms.Job("examples/table_reach.toml", seed=s) for s in range(100)]
    for r in ms.plan_many(jobs, workers=2):          # results as they finish
        print(r.index, r.status, r.time_s)
    with ms.Memory("tasks.db") as mem:               # memory building: the solved tasks learned
        batch = ms.plan_many(jobs, learn_into=mem)
        results = list(batch); batch.counts["lost"]  # tasks whose worker died (not learned)

A :class:`Job` names what to plan by reference (a scene file or its text, a model name or
files, a task, a seed, settings): it pickles in a few hundred bytes, and each worker loads a
model or scene once and keeps it for the jobs that follow. Plans are seeded, so the same jobs
give the same plans, bit for bit, whichever backend and however many workers.

Backends (``backend=``):

- ``"process"``: worker processes of this machine, started by the ``forkserver`` method
  (``spawn`` where there is none): a worker is forked from a clean server process that has
  imported multiskill and started no thread, never from this process, whose threads (Rayon's
  pool after a ``check_batch``, a viewer) a fork would copy in an unknown state. Each worker
  has one job at a time, so a worker that dies (a signal, a crash of native code, the OOM
  killer) costs exactly its job, reported as ``worker_died``; a job that runs ``grace`` seconds
  past its own time limit (a constraint that never returns) has its worker killed
  (``worker_timeout``). Either way a fresh worker takes its place and the batch goes on.
- ``"ray"``: Ray tasks (``pip install "multiskill[ray]"``), on a local Ray or a cluster
  (``docs/batch.md``); the same statuses.
- ``"serial"``: one after another in this process (a crash of native code here ends it).
- ``"auto"`` (default): Ray when it is imported and initialised (or ``ray_address`` is
  given), else processes when ``workers`` > 1, else serial.

A job that cannot run is a result with a status, never an exception that loses the batch:
``bad_job`` (a bad scene, model, task or setting: a :class:`~multiskill.errors.MultiskillError`),
``internal_error`` (a Rust panic, caught), ``error`` (another exception, e.g. from a
constraint), ``worker_died``, ``worker_timeout``; otherwise the planner's status (``solved``,
``timed_out``...). Ctrl-C stops the workers and raises ``KeyboardInterrupt`` from the
iteration; what was yielded before is kept (and what was learned is in the memory).

Memory building (``learn_into=``): the workers plan and send back each solved task's record;
this process is the memory's one writer, adding what arrives (everything that arrived
together in one transaction) before yielding it. Nothing is written by workers, so a worker
that dies loses only the task it had (counted in ``Batch.counts["lost"]``), and workers need
no shared file system (a Ray cluster's nodes). ``docs/batch.md`` says why and where this
stops scaling.
"""

from __future__ import annotations

import collections
import json
import math
import multiprocessing
import multiprocessing.connection
import os
import pickle
import signal
import sys
import time
from dataclasses import dataclass, field
from typing import Any, Callable, Dict, Iterable, Iterator, List, Mapping, Optional, Sequence, Tuple, Union

from . import _native
from .errors import InternalError, InvalidArgumentError, MultiskillError

__all__ = ["Job", "BatchResult", "Batch", "plan_many", "jobs_for", "BATCH_STATUSES", "BACKENDS"]

BACKENDS = ("auto", "ray", "process", "serial")

#: Statuses of a job that did not give a planner result (the planner's own are
#: ``_native.STATUS_CODES``).
BATCH_STATUSES = ("bad_job", "internal_error", "error", "worker_died", "worker_timeout")

#: A job this many seconds past its own time limit has its worker killed (the planner honours
#: the limit itself; this is for code that does not return, e.g. a Python constraint).
DEFAULT_GRACE_S = 30.0

PathLike = Union[str, "os.PathLike[str]"]


# --- jobs ------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Job:
    """One planning task, by reference (cheap to send to a worker).

    ``scene``: the scene file's path; with ``scene_text`` (TOML text) it only names the
    scene and anchors its relative file references. ``model``: a built-in model name, a robot
    name, a URDF path (with ``limbs``) or a :class:`~multiskill.Humanoid` (sent as its
    reference); None: the model the scene names. ``task``: as :func:`multiskill.plan`'s
    (None: the scene's). ``settings``: planner settings. ``constraints``: as ``ms.plan``'s,
    callables that pickle (module-level functions). ``recheck``: re-check a solved plan at
    5 mm / 0.5° in the worker (``BatchResult.recheck``).
    """

    scene: str
    seed: int = 0
    task: Optional[Mapping[str, Any]] = None
    settings: Mapping[str, Any] = field(default_factory=dict)
    time_limit: float = 10.0
    model: Optional[str] = None
    limbs: Optional[str] = None
    scene_text: Optional[str] = None
    constraints: Tuple[Callable[..., Any], ...] = ()
    recheck: bool = False

    def __post_init__(self) -> None:
        if isinstance(self.scene, os.PathLike):
            object.__setattr__(self, "scene", os.fspath(self.scene))
        if not isinstance(self.scene, str):
            raise InvalidArgumentError(f"scene: expected a scene file's path (str), got {type(self.scene).__name__} (a Scene object: pass its path, or scene_text=)")
        if self.scene_text is not None and not isinstance(self.scene_text, str):
            raise InvalidArgumentError(f"scene_text: expected TOML text (str), got {type(self.scene_text).__name__}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise InvalidArgumentError(f"seed: expected a whole number >= 0, got {self.seed!r}")
        if isinstance(self.time_limit, bool) or not isinstance(self.time_limit, (int, float)) or not (self.time_limit > 0 and math.isfinite(self.time_limit)):
            raise InvalidArgumentError(f"time_limit: expected a finite number of seconds > 0, got {self.time_limit!r}")
        if not isinstance(self.settings, Mapping):
            raise InvalidArgumentError(f"settings: expected a dict, got {type(self.settings).__name__}")
        for k in ("seed", "time_limit"):
            if k in self.settings:
                raise InvalidArgumentError(f"settings: {k} is a field of the Job (Job(..., {k}=...)), not a setting")
        object.__setattr__(self, "settings", dict(self.settings))
        if self.task is not None and not isinstance(self.task, Mapping):
            raise InvalidArgumentError(f"task: expected None or a dict (hand=, target=, ...), got {type(self.task).__name__}")
        if self.task is not None:
            object.__setattr__(self, "task", dict(self.task))
        model = self.model
        if model is not None and not isinstance(model, (str, os.PathLike)):
            from ._humanoid import Humanoid

            if not isinstance(model, Humanoid):
                raise InvalidArgumentError(f"model: expected a model name, a URDF path or a Humanoid, got {type(model).__name__}")
            model, limbs = _model_reference(model)
            object.__setattr__(self, "model", model)
            object.__setattr__(self, "limbs", limbs)
        elif isinstance(model, os.PathLike):
            object.__setattr__(self, "model", os.fspath(model))
        if self.limbs is not None:
            object.__setattr__(self, "limbs", os.fspath(self.limbs))
        cs = self.constraints
        if cs is None:
            cs = ()
        if callable(cs):
            cs = (cs,)
        cs = tuple(cs)
        if not all(callable(c) for c in cs):
            raise InvalidArgumentError("constraints: expected callables (q) -> bool | str")
        object.__setattr__(self, "constraints", cs)

    def to_dict(self) -> Dict[str, Any]:
        """The job as JSON-able fields (a results line's ``job``; constraints by name)."""
        return {
            "scene": self.scene,
            "seed": self.seed,
            "task": self.task,
            "settings": self.settings,
            "time_limit": self.time_limit,
            "model": self.model,
            "limbs": self.limbs,
            "scene_text": self.scene_text is not None,
            "constraints": [getattr(c, "__qualname__", repr(c)) for c in self.constraints],
        }


def _model_reference(h: Any) -> Tuple[str, Optional[str]]:
    """A Humanoid as (model, limbs): the same recipe its pickling uses."""
    src = h.source
    if src.startswith("builtin:") or src.startswith("robot:"):
        return src.split(":", 1)[1], None
    return h.urdf_path, h.limbs_path


def _as_job(j: Any, i: int) -> Job:
    if isinstance(j, Job):
        return j
    if isinstance(j, Mapping):
        try:
            return Job(**j)
        except TypeError as e:
            raise InvalidArgumentError(f"jobs[{i}]: {e}") from None
    raise InvalidArgumentError(f"jobs[{i}]: expected a Job or a dict of its fields, got {type(j).__name__}")


# --- one job, where it runs ------------------------------------------------------------------


class _Loaded:
    """What a worker keeps between jobs: scenes and models, loaded once each."""

    def __init__(self) -> None:
        self.scenes: Dict[Tuple[str, Optional[str]], Any] = {}
        self.models: Dict[Tuple[str, Optional[str]], Any] = {}

    def scene(self, job: Job):
        from ._scene import Scene

        key = (job.scene, job.scene_text)
        if key not in self.scenes:
            self.scenes[key] = Scene.load(job.scene) if job.scene_text is None else Scene.parse(job.scene_text, path=job.scene)
        return self.scenes[key]

    def humanoid(self, job: Job, scene):
        from ._humanoid import Humanoid

        if job.model is None:
            p = scene.placement
            key = ("scene:" + json.dumps(None if p is None else p["model"], sort_keys=True), None)
            if key not in self.models:
                self.models[key] = scene.load_humanoid()
        else:
            key = (job.model, job.limbs)
            if key not in self.models:
                self.models[key] = Humanoid.load(job.model, job.limbs)
        return self.models[key]


def _summary(data: Dict[str, Any]) -> Dict[str, Any]:
    keep = ("status", "start_reason", "task", "settings", "skills", "stats", "duration", "model", "seed")
    return {k: data[k] for k in keep if k in data}


def _run_job(job: Job, loaded: _Loaded, learn: bool, keep_plans: bool, fps: float) -> Dict[str, Any]:
    """Plans one job; every failure is an outcome (a dict), never an exception."""
    from .planning import Plan, _task_args

    t0 = time.perf_counter()
    out: Dict[str, Any] = {"worker": os.getpid()}
    try:
        scene = loaded.scene(job)
        h = loaded.humanoid(job, scene)
        result = _native._plan(
            h, scene, seed=job.seed, time_limit=job.time_limit, settings=dict(job.settings) or None,
            constraints=list(job.constraints) or None, learn=learn, **_task_args(job.task),
        )
        plan = Plan._from_result(result, h, scene, dict(result.task), job.seed)
        plan._data["guided_by"] = None  # as ms.plan writes it: a batch plan is not guided
        data = plan.to_dict(fps) if keep_plans else dict(plan._data)
        out.update(status=result.status, summary=_summary(data), plan=data if keep_plans else None)
        if learn and result.record is not None:
            out["record"] = result.record
        if job.recheck and result.status == "solved":
            out["recheck"] = result.recheck(h, scene)
    except InternalError as e:
        out.update(status="internal_error", error=str(e))
    except MultiskillError as e:
        out.update(status="bad_job", error=f"{type(e).__name__}: {e}")
    except KeyboardInterrupt:
        raise
    except Exception as e:  # a constraint's own exception, or anything else: this job's outcome
        out.update(status="error", error=f"{type(e).__name__}: {e}")
    out["wall_s"] = time.perf_counter() - t0
    return out


# --- results ---------------------------------------------------------------------------------


@dataclass
class BatchResult:
    """The outcome of one job: ``index`` (its position in the jobs), ``job``, ``status``
    (the planner's, or one of :data:`BATCH_STATUSES`), ``error`` (why, for those), ``summary``
    (status, skills, stats, duration, settings, task), ``plan_data`` (the plan file's contents,
    with ``keep_plans``), ``record`` (the task record's JSON, when learning), ``memory_id``,
    ``recheck`` (with ``Job.recheck``: None or the first failure), ``worker`` (pid or Ray
    node) and ``wall_s`` (the job's time in its worker, loading included)."""

    index: int
    job: Job
    status: str
    error: Optional[str] = None
    summary: Dict[str, Any] = field(default_factory=dict)
    plan_data: Optional[Dict[str, Any]] = None
    record: Optional[str] = None
    memory_id: Optional[int] = None
    recheck: Optional[str] = None
    worker: Optional[Any] = None
    wall_s: Optional[float] = None

    @property
    def solved(self) -> bool:
        return self.status == "solved"

    @property
    def plan(self):
        """The plan as a :class:`multiskill.Plan` (as loaded from its file), or None."""
        from .planning import Plan

        return None if self.plan_data is None else Plan(self.plan_data)

    @property
    def time_s(self) -> Optional[float]:
        """The planner's own time (``stats["time_total"]``), or None."""
        st = self.summary.get("stats")
        return None if st is None else st.get("time_total")

    def to_dict(self) -> Dict[str, Any]:
        """One results line (``multiskill batch``'s JSON lines; docs/batch.md)."""
        s = self.summary
        return {
            "index": self.index,
            "scene": self.job.scene,
            "model": (s.get("model") or {}).get("name") if s else self.job.model,
            "seed": self.job.seed,
            "status": self.status,
            "error": self.error,
            "time_s": self.time_s,
            "wall_s": self.wall_s,
            "duration": s.get("duration"),
            "skills": [k["skill"] for k in s.get("skills", [])],
            "stats": s.get("stats"),
            "settings": s.get("settings", self.job.settings),
            "task": s.get("task", self.job.task),
            "memory_id": self.memory_id,
            "recheck": self.recheck,
            "worker": self.worker,
        }


def _result(index: int, job: Job, out: Dict[str, Any]) -> BatchResult:
    return BatchResult(
        index=index, job=job, status=out["status"], error=out.get("error"), summary=out.get("summary") or {},
        plan_data=out.get("plan"), record=out.get("record"), recheck=out.get("recheck"), worker=out.get("worker"),
        wall_s=out.get("wall_s"),
    )


# --- progress --------------------------------------------------------------------------------


class _Progress:
    """A one-line progress report on stderr (every 0.2 s on a terminal, every 5 s otherwise)."""

    def __init__(self, total: Optional[int], enabled: bool, backend: str, workers: int) -> None:
        self.total, self.enabled, self.label = total, enabled, f"{backend}, {workers} worker{'s' if workers != 1 else ''}"
        self.t0 = self.last = time.monotonic()
        self.tty = enabled and sys.stderr.isatty()
        self.done = self.solved = self.failed = 0
        self.shown = -1  # the count last shown

    def update(self, r: BatchResult, force: bool = False) -> None:
        self.done += 1
        self.solved += r.status == "solved"
        self.failed += r.status in BATCH_STATUSES
        self._show(force)

    def _show(self, force: bool = False) -> None:
        if not self.enabled:
            return
        now = time.monotonic()
        if self.shown == self.done or (not force and now - self.last < (0.2 if self.tty else 5.0) and self.done != self.total):
            return
        self.last, self.shown = now, self.done
        el = now - self.t0
        rate = self.done / el if el > 0 else 0.0
        of = f"/{self.total}" if self.total is not None else ""
        eta = f", {(self.total - self.done) / rate:.0f} s left" if self.total and rate > 0 and self.done < self.total else ""
        bar = ""
        if self.total:
            n = int(20 * self.done / self.total)
            bar = "[" + "#" * n + "." * (20 - n) + "] "
        line = f"{bar}{self.done}{of} planned ({self.solved} solved, {self.failed} failed), {rate:.1f}/s{eta} [{self.label}]"
        print(("\r" + line + " " * 4) if self.tty else line, end="" if self.tty else "\n", file=sys.stderr, flush=True)

    def close(self) -> None:
        if self.enabled and self.shown >= 0 or self.done:
            self._show(force=True)
            if self.tty and self.enabled:
                print(file=sys.stderr, flush=True)


# --- backends --------------------------------------------------------------------------------


# Each backend yields lists: the results that arrived together (one memory transaction).


def _serial(jobs: Iterator[Tuple[int, Job]], opts: "_Options") -> Iterator[List[BatchResult]]:
    loaded = _Loaded()
    for i, job in jobs:
        yield [_result(i, job, _run_job(job, loaded, opts.learn, opts.keep_plans, opts.fps))]


def _mp_context():
    methods = multiprocessing.get_all_start_methods()
    if "forkserver" in methods:
        ctx = multiprocessing.get_context("forkserver")
        # The server imports multiskill once; every worker forked from it starts with it loaded.
        ctx.set_forkserver_preload(["multiskill"])
        return ctx
    return multiprocessing.get_context("spawn")


def _worker_main(conn, learn: bool, keep_plans: bool, fps: float) -> None:
    """A process-pool worker: one job at a time from ``conn``, its outcome sent back."""
    # Ctrl-C reaches the whole process group: the parent decides what stops (it stops us).
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    loaded = _Loaded()
    while True:
        try:
            msg = conn.recv()
        except (EOFError, OSError):  # the parent is gone
            return
        if msg is None:
            return
        index, blob = msg
        try:
            job = pickle.loads(blob)
        except Exception as e:  # e.g. a constraint defined in the caller's __main__
            conn.send((index, {"status": "bad_job", "worker": os.getpid(), "error": f"the job cannot be read in a worker process: {type(e).__name__}: {e} "
                               "(its constraints must be importable there: module-level functions of an importable module)"}))
            continue
        conn.send((index, _run_job(job, loaded, learn, keep_plans, fps)))


#: Jobs queued per worker: the next one is in its pipe while it plans the current one, so it
#: never waits for a round trip. When a worker dies, only the job at the head of its queue
#: (the one it was planning) is lost; the queued one goes to another worker.
QUEUED_PER_WORKER = 2


class _Worker:
    def __init__(self, ctx, opts: "_Options") -> None:
        parent, child = ctx.Pipe(duplex=True)
        self.proc = ctx.Process(target=_worker_main, args=(child, opts.learn, opts.keep_plans, opts.fps), daemon=True, name="multiskill-batch-worker")
        self.proc.start()
        child.close()
        self.conn = parent
        self.jobs: "collections.deque[Tuple[int, Job]]" = collections.deque()
        self.deadline = math.inf  # of the job at the head (the one being planned)
        self.grace = opts.grace

    def give(self, index: int, job: Job, blob: bytes) -> None:
        if not self.jobs:
            self.deadline = time.monotonic() + job.time_limit + self.grace
        self.jobs.append((index, job))
        self.conn.send((index, blob))

    def finished(self) -> Tuple[int, Job]:
        """The head job is done: the next one (already sent) starts now."""
        done = self.jobs.popleft()
        self.deadline = time.monotonic() + self.jobs[0][1].time_limit + self.grace if self.jobs else math.inf
        return done

    def kill(self) -> None:
        if self.proc.is_alive():
            self.proc.kill()
        self.proc.join(5)
        self.conn.close()


def _processes(jobs: Iterator[Tuple[int, Job]], opts: "_Options", batch: "Batch") -> Iterator[List[BatchResult]]:
    ctx = _mp_context()
    workers: List[_Worker] = []
    again: "collections.deque[Tuple[int, Job]]" = collections.deque()  # queued behind a job whose worker died

    def next_job() -> Optional[Tuple[int, Job]]:
        return again.popleft() if again else next(jobs, None)

    unsendable: List[BatchResult] = []

    def fill(w: _Worker) -> None:
        while len(w.jobs) < QUEUED_PER_WORKER:
            nj = next_job()
            if nj is None:
                return
            # Pickled here and unpickled in the worker: a job that does not survive either
            # (a lambda constraint) is that job's result alone.
            try:
                blob = pickle.dumps(nj[1])
            except Exception as e:
                unsendable.append(BatchResult(index=nj[0], job=nj[1], status="bad_job",
                                              error=f"the job cannot be sent to a worker process: {type(e).__name__}: {e} (constraints must be module-level functions)"))
                continue
            w.give(nj[0], nj[1], blob)

    try:
        for _ in range(opts.workers):
            w = _Worker(ctx, opts)
            workers.append(w)
            fill(w)
        batch._pids = lambda: [w.proc.pid for w in workers]
        while any(w.jobs for w in workers) or unsendable:
            busy = [w for w in workers if w.jobs]
            timeout = 0.0 if unsendable or not busy else max(0.0, min(w.deadline for w in busy) - time.monotonic())
            ready = multiprocessing.connection.wait([w.conn for w in busy] + [w.proc.sentinel for w in busy], timeout=timeout) if busy else []
            arrived: List[BatchResult] = unsendable[:]
            del unsendable[:]
            for k, w in enumerate(workers):
                if not w.jobs:
                    continue
                gone = False
                while w.jobs and w.conn.poll():  # every answer it sent, before judging it dead
                    try:
                        index, out = w.conn.recv()
                    except (EOFError, OSError):
                        gone = True
                        break
                    i, job = w.finished()
                    assert i == index, "a worker answered out of order"
                    arrived.append(_result(i, job, out))
                if not w.jobs:
                    continue
                dead = gone or w.proc.sentinel in ready or not w.proc.is_alive()
                if not (dead or time.monotonic() >= w.deadline):
                    continue
                i, job = w.jobs.popleft()
                if dead:
                    w.proc.join(5)
                    code = w.proc.exitcode
                    why = f"the worker process died (signal {-code})" if code is not None and code < 0 else f"the worker process exited (code {code})"
                    arrived.append(BatchResult(index=i, job=job, status="worker_died", error=why, worker=w.proc.pid))
                else:
                    arrived.append(BatchResult(index=i, job=job, status="worker_timeout", worker=w.proc.pid,
                                               error=f"no answer {opts.grace:g} s past the job's time limit ({job.time_limit:g} s): the worker was stopped"))
                again.extendleft(reversed(w.jobs))  # not started: they go to the next worker free
                w.kill()
                workers[k] = _Worker(ctx, opts)
            for w in workers:  # top the queues up
                fill(w)
            if arrived:
                yield arrived
        for w in workers:
            try:
                w.conn.send(None)
            except OSError:
                pass
        for w in workers:
            w.proc.join(5)
    finally:
        for w in workers:  # on Ctrl-C, an error, or an abandoned iteration: stop them now
            w.kill()
        batch._pids = lambda: []


_RAY_TASK = None
# In a Ray worker process: the scenes and models its tasks loaded, kept for the next ones.
_WORKER_LOADED: Optional[_Loaded] = None


def _ray_run(job: Job, learn: bool, keep_plans: bool, fps: float) -> Dict[str, Any]:
    """A Ray task: one job, with the worker process's loaded scenes and models kept."""
    global _WORKER_LOADED
    if _WORKER_LOADED is None:
        _WORKER_LOADED = _Loaded()
    out = _run_job(job, _WORKER_LOADED, learn, keep_plans, fps)
    try:
        import ray

        out["worker"] = ray.get_runtime_context().get_node_id()[:12] + f"/{os.getpid()}"
    except Exception:  # the node's id is only for the report
        pass
    return out


def _ray_available() -> bool:
    try:
        import ray  # noqa: F401
    except ImportError:
        return False
    return True


def _ray(jobs: Iterator[Tuple[int, Job]], opts: "_Options") -> Iterator[List[BatchResult]]:
    try:
        import ray
        from ray.exceptions import GetTimeoutError, RayError, TaskCancelledError, WorkerCrashedError
    except ImportError:
        from .errors import MissingPackageError

        raise MissingPackageError('backend "ray": Ray is not installed (pip install "multiskill[ray]")', "ray") from None
    if not ray.is_initialized():
        # No address: Ray's own rule (RAY_ADDRESS, else a new local Ray); "auto": `ray start`'s.
        ray.init(address=opts.ray_address, log_to_driver=False, include_dashboard=False)
    global _RAY_TASK
    if _RAY_TASK is None:
        _RAY_TASK = ray.remote(max_retries=0, num_cpus=1)(_ray_run)
    # A few tasks in flight per CPU of the cluster (hides the round trip: Ray queues them on
    # the workers); a task waits at most a few others' time before it starts, which its
    # deadline allows for (counted from submission).
    cpus = int(ray.cluster_resources().get("CPU", 1))
    window = 4 * max(1, opts.workers if opts.workers_given else cpus)
    pending: Dict[Any, Tuple[int, Job, float]] = {}

    def submit() -> bool:
        nj = next(jobs, None)
        if nj is None:
            return False
        i, job = nj
        ref = _RAY_TASK.remote(job, opts.learn, opts.keep_plans, opts.fps)
        pending[ref] = (i, job, time.monotonic() + 4 * job.time_limit + opts.grace + 5.0)
        return True

    try:
        while len(pending) < window and submit():
            pass
        while pending:
            timeout = max(0.0, min(d for _, _, d in pending.values()) - time.monotonic())
            done, _ = ray.wait(list(pending), num_returns=1, timeout=timeout)
            arrived = []
            # Whatever else is finished by now comes too (one memory transaction for them).
            if done:
                more, _ = ray.wait([r for r in pending if r not in done], num_returns=len(pending) - len(done), timeout=0)
                done = done + more
            for ref in done:
                i, job, _ = pending.pop(ref)
                try:
                    arrived.append(_result(i, job, ray.get(ref)))
                except WorkerCrashedError as e:
                    arrived.append(BatchResult(index=i, job=job, status="worker_died", error=f"the Ray worker died: {type(e).__name__}"))
                except TaskCancelledError:
                    arrived.append(BatchResult(index=i, job=job, status="worker_timeout", error="cancelled past its deadline"))
                except RayError as e:
                    arrived.append(BatchResult(index=i, job=job, status="worker_died", error=f"{type(e).__name__}: {str(e).splitlines()[0] if str(e) else ''}"))
            now = time.monotonic()
            for ref, (i, job, deadline) in list(pending.items()):
                if now >= deadline:
                    ray.cancel(ref, force=True)
                    pending.pop(ref)
                    arrived.append(BatchResult(index=i, job=job, status="worker_timeout", error=f"no answer {opts.grace:g} s past the job's time limit ({job.time_limit:g} s): the task was cancelled"))
            while len(pending) < window and submit():
                pass
            if arrived:
                yield arrived
    finally:
        for ref in pending:
            try:
                ray.cancel(ref, force=True)
            except Exception:  # cancelling what may already be finished
                pass


# --- the batch -------------------------------------------------------------------------------


@dataclass
class _Options:
    backend: str
    workers: int
    workers_given: bool
    learn: bool
    keep_plans: bool
    fps: float
    grace: float
    ray_address: Optional[str]


class Batch:
    """The running batch :func:`plan_many` returns: iterate it for :class:`BatchResult`\\ s.

    ``counts``: ``done``, ``solved``, ``failed`` (a status of :data:`BATCH_STATUSES`),
    ``learned`` (records added to the memory), ``duplicates`` (records the memory already
    held), ``lost`` (jobs whose worker died or was stopped: their task is not learned).
    ``backend``, ``workers``; ``worker_pids()`` (process backend); ``close()`` stops it (also
    on leaving a ``with`` block)."""

    def __init__(self, jobs: List[Job], opts: _Options, memory, ordered: bool, progress: bool) -> None:
        self.backend, self.workers = opts.backend, opts.workers
        self.counts = {"done": 0, "solved": 0, "failed": 0, "learned": 0, "duplicates": 0, "lost": 0}
        self._jobs, self._opts, self._memory, self._ordered = jobs, opts, memory, ordered
        self._progress = _Progress(len(jobs), progress, opts.backend, opts.workers)
        self._pids: Callable[[], List[int]] = lambda: []
        self._owns_memory = False  # opened from a path here: closed at the end
        self._gen = self._run()

    def worker_pids(self) -> List[int]:
        """The process ids of the pool's workers now (process backend; else empty)."""
        return list(self._pids())

    def __iter__(self) -> "Batch":
        return self

    def __next__(self) -> BatchResult:
        return next(self._gen)

    def close(self) -> None:
        self._gen.close()

    def __enter__(self) -> "Batch":
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    def _source(self) -> Iterator[List[BatchResult]]:
        numbered = iter(list(enumerate(self._jobs)))
        o = self._opts
        if o.backend == "serial":
            return _serial(numbered, o)
        if o.backend == "process":
            return _processes(numbered, o, self)
        return _ray(numbered, o)

    def _learn(self, arrived: List[BatchResult]) -> None:
        """The single writer: the solved tasks' records that arrived together, one transaction."""
        with_record = [r for r in arrived if r.record is not None]
        if not with_record:
            return
        before = len(self._memory)
        ids = self._memory.add_many([r.record for r in with_record])
        added = len(self._memory) - before
        for r, i in zip(with_record, ids):
            r.memory_id = i
        self.counts["learned"] += added
        self.counts["duplicates"] += len(with_record) - added

    def _count(self, r: BatchResult) -> None:
        c = self.counts
        c["done"] += 1
        c["solved"] += r.status == "solved"
        c["failed"] += r.status in BATCH_STATUSES
        c["lost"] += r.status in ("worker_died", "worker_timeout")
        self._progress.update(r)

    def _run(self) -> Iterator[BatchResult]:
        src = self._source()
        held: Dict[int, BatchResult] = {}
        next_index = 0
        try:
            while True:
                try:
                    group = next(src)  # what the backend had ready together
                except StopIteration:
                    break
                for r in group:
                    self._count(r)
                if self._ordered:  # released (and learned) in the jobs' order: the serial memory's ids
                    held.update((r.index, r) for r in group)
                    group = []
                    while next_index in held:
                        group.append(held.pop(next_index))
                        next_index += 1
                if self._memory is not None and group:
                    self._learn(group)  # committed before anyone sees the result
                yield from group
        finally:
            src.close()  # stops the workers (Ctrl-C, an abandoned iteration, the end)
            if self._memory is not None and held:  # finished, held back for the order: kept too
                self._learn([held[i] for i in sorted(held)])
            if self._owns_memory:
                self._memory.close()
            self._progress.close()


def plan_many(
    jobs: Iterable[Union[Job, Mapping[str, Any]]],
    backend: str = "auto",
    workers: Optional[int] = None,
    progress: bool = True,
    ordered: bool = False,
    learn_into=None,
    keep_plans: bool = True,
    fps: float = 60.0,
    grace: float = DEFAULT_GRACE_S,
    ray_address: Optional[str] = None,
) -> Batch:
    """Plans many jobs; returns a :class:`Batch` that yields a :class:`BatchResult` per job
    as each finishes (``ordered=True``: in the jobs' order).

    ``jobs``: :class:`Job`\\ s or dicts of their fields. ``backend``: ``"auto"``, ``"ray"``,
    ``"process"``, ``"serial"`` (module docstring). ``workers``: processes (default: the cores
    this process may use); for Ray, tasks in flight (default: the cluster's CPUs).
    ``progress``: a progress line on stderr. ``learn_into``: a :class:`multiskill.Memory` (or
    its path) that the solved tasks are added to, by this process, as they arrive.
    ``keep_plans``: each result carries its plan file's contents (trajectory at ``fps``);
    False: only the summary (cheaper for large batches). ``grace``: seconds past a job's time
    limit before its worker is stopped. ``ray_address``: a Ray cluster to connect to (implies
    Ray; ``"auto"``: the one ``ray start`` runs here).
    """
    if backend not in BACKENDS:
        raise InvalidArgumentError(f"backend: {backend!r} is not one of {', '.join(BACKENDS)}")
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
        raise InvalidArgumentError(f"workers: expected a whole number >= 1 or None, got {workers!r}")
    if not (isinstance(grace, (int, float)) and grace >= 0 and math.isfinite(grace)):
        raise InvalidArgumentError(f"grace: expected a finite number of seconds >= 0, got {grace!r}")
    from .trajectory import _check_fps

    _check_fps(fps, 0.0)
    job_list = [_as_job(j, i) for i, j in enumerate(jobs)]
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
    n = workers if workers is not None else cores
    if backend == "auto":
        ray_mod = sys.modules.get("ray")
        if ray_address is not None or (ray_mod is not None and ray_mod.is_initialized()):
            backend = "ray"
        elif n > 1 and len(job_list) > 1:
            backend = "process"
        else:
            backend = "serial"
    if backend == "process":
        n = max(1, min(n, len(job_list)))
    if backend == "serial":
        n = 1
    memory = learn_into
    if memory is not None and not hasattr(memory, "add_many"):
        from .memory import Memory

        memory = Memory(memory)
    opts = _Options(backend, n, workers is not None, memory is not None, keep_plans, float(fps), float(grace), ray_address)
    batch = Batch(job_list, opts, memory, ordered, progress)
    batch._owns_memory = memory is not learn_into
    return batch


def jobs_for(scenes: Sequence[PathLike], seeds: Iterable[int], **fields: Any) -> List[Job]:
    """Scenes × seeds as jobs (the scene outer), every other field the same."""
    seeds = list(seeds)
    return [Job(scene=os.fspath(s), seed=seed, **fields) for s in scenes for seed in seeds]
