"""``multiskill.plan`` and :class:`Plan`: the multi-skill planner (paper §3, Algorithm 1).

::

    import multiskill as ms
    h = ms.Humanoid.builtin("human")
    scene = ms.Scene.load("examples/table_reach.toml")
    plan = ms.plan(h, scene, seed=0)      # plan.status == "solved"
    plan.save("plan.json")
    plan.trajectory(fps=60).to_bvh("plan.bvh")

The plan file (``plan.save(path)``, ``Plan.load(path)``) is JSON, format
``"multiskill.plan/1"``: the model reference, the scene path, the task, the settings, the
skill sequence, the trajectory (60 fps by default) and the statistics. See
``docs/plan-format.md``.
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path
from typing import Any, Dict, List, Mapping, Optional, Union

import numpy as np

from . import _native
from ._humanoid import Humanoid
from ._scene import Scene, Task
from .errors import FileError, InvalidArgumentError, MultiskillError, ParseError
from .trajectory import Trajectory, _check_fps

__all__ = ["plan", "Plan", "PLAN_FORMAT", "settings_schema", "settings_markdown"]

PLAN_FORMAT = "multiskill.plan/1"
PathLike = Union[str, "os.PathLike[str]"]


_TASK_KEYS = ("hand", "target", "tolerance", "orientation", "orientation_rpy_deg", "angular_tolerance_deg")


def _float_array(v: Any, field: str) -> np.ndarray:
    """``v`` as a float array (real numbers only), or an error naming ``field``."""
    try:
        a = np.asarray(v)
        if a.dtype.kind not in "iuf":
            raise TypeError(a.dtype)
        return a.astype(float)
    except (TypeError, ValueError):
        raise InvalidArgumentError(f"{field}: expected numbers, got {v!r}") from None


def _task_args(task: Any) -> Dict[str, Any]:
    """The task as ``_native._plan``'s keyword arguments; the core resolves it against the
    scene's ``[task]`` (and fills in the defaults)."""
    if task is None:
        return {}
    if isinstance(task, Task):
        out: Dict[str, Any] = {"hand": task.hand, "target": [float(v) for v in task.target], "tolerance": float(task.tolerance)}
        if task.orientation is not None:
            out["orientation"] = np.asarray(task.orientation, dtype=float).tolist()
        return out
    if isinstance(task, Mapping):
        unknown = set(task) - set(_TASK_KEYS)
        if unknown:
            raise InvalidArgumentError(f"task: unknown keys {sorted(unknown)} ({', '.join(_TASK_KEYS)})")
        out = {}
        for k in _TASK_KEYS:
            if k in task and task[k] is not None:
                out[k] = task[k]
        if "target" in out:
            t = _float_array(out["target"], "task.target")
            if t.shape != (3,):
                raise InvalidArgumentError(f"task.target: expected 3 numbers, got shape {t.shape}")
            out["target"] = t.tolist()
        for k in ("tolerance", "angular_tolerance_deg"):
            if k in out and not (isinstance(out[k], (int, float, np.integer, np.floating)) and not isinstance(out[k], bool)):
                raise InvalidArgumentError(f"task.{k}: expected a number, got {out[k]!r}")
        if "hand" in out and not isinstance(out["hand"], str):
            raise InvalidArgumentError(f"task.hand: expected \"left\", \"right\" or \"either\", got {out['hand']!r}")
        if "orientation_rpy_deg" in out:
            r = _float_array(out["orientation_rpy_deg"], "task.orientation_rpy_deg")
            if r.shape != (3,):
                raise InvalidArgumentError(f"task.orientation_rpy_deg: expected 3 numbers, got shape {r.shape}")
            out["orientation_rpy_deg"] = r.tolist()
        if "orientation" in out:
            r = _float_array(out["orientation"], "task.orientation")
            if r.shape != (3, 3):
                raise InvalidArgumentError(f"task.orientation: expected a (3, 3) rotation matrix, got shape {r.shape}")
            out["orientation"] = r.tolist()
        return out
    raise InvalidArgumentError(f"task: expected None, a Task or a dict, got {type(task).__name__}")


def settings_schema() -> List[Dict[str, Any]]:
    """The planner settings: name, kind, unit, doc and default of each (the core's one
    declaration; ``docs/planner-settings.md`` is made from it)."""
    return [dict(d) for d in _native.planner_settings()]


def settings_markdown() -> str:
    """The settings table of ``docs/planner-settings.md`` (made from the declaration)."""
    lines = ["| setting | default | kind | unit | meaning |", "|---|---|---|---|---|"]
    for d in settings_schema():
        default = "none" if d["default"] is None else (str(d["default"]).lower() if isinstance(d["default"], bool) else f"{d['default']:g}" if isinstance(d["default"], float) else str(d["default"]))
        lines.append(f"| `{d['name']}` | {default} | {d['kind']} | {d['unit'] or '—'} | {d['doc']} |")
    return "\n".join(lines)


def plan(
    h: Humanoid,
    scene: Scene,
    task: Any = None,
    seed: int = 0,
    time_limit: float = 10.0,
    q=None,
    progress=None,
    constraints=None,
    skills=None,
    planner: str = "multi_skill",
    settings: Optional[Mapping[str, Any]] = None,
    memory=None,
    learn: bool = False,
    retrieval: str = "similarity",
    carry: Optional[str] = None,
    demonstration: Any = None,
    physics: Optional[str] = None,
    **more_settings: Any,
) -> "Plan":
    """Plans a reaching task: whether to reach, bend and reach, or step first.

    ``task``: None (the scene's ``[task]``), a :class:`Task`, or ``dict(hand=, target=,
    tolerance=, orientation=, orientation_rpy_deg=, angular_tolerance_deg=)``; parts left out
    come from the scene's task and the defaults. ``q``: the start configuration (default:
    standing where the scene places the humanoid). ``seed``: the same seed gives the same
    plan. ``time_limit`` (s) is always honoured; Ctrl-C stops the search cleanly
    (KeyboardInterrupt). ``progress``: called with the elapsed seconds about twice a second
    on long searches. ``constraints``: callables ``(q) -> bool | str`` that every
    configuration of the plan must satisfy (False or a string refuses it; an exception
    stops the search and is raised). ``skills``: the skill base to plan with (a list of
    :mod:`multiskill.skills` objects; default: a reach for each hand the task allows, balance
    and step). ``planner``: which planner (``_native.PLANNERS``; ``"multi_skill"``, Algorithm 1).

    Planner settings (``settings={...}`` or as keywords, the same either way): see
    :func:`settings_schema` and ``docs/planner-settings.md``; ``Plan.settings`` holds every
    one used, and ``ms.plan(h, scene, **plan.settings)`` plans the same again.

    ``memory``: a :class:`multiskill.Memory`; the most similar remembered task's attractors
    guide the reaching search (:mod:`multiskill.learning`; ``Plan.guided_by`` says which, or
    None when nothing similar is stored); ``retrieval``: ``"similarity"`` (the paper's) or
    ``"start_goal"`` (by start and goal alone, for comparison) or ``"none"`` (from scratch,
    to learn only). ``learn=True``: a solved task is added to
    ``memory`` (``Plan.memory_id``).

    A scene whose ``[task]`` is a relocation (``kind = "relocate"``, docs/scene-format.md)
    plans the carry of the held object from ``from`` to ``to`` keeping the scene's constraint
    (a demonstration's segments, or a keyword); ``carry`` replaces it (``"none"``,
    ``"orientation"``, ``"line"``, ``"position"``: e.g. the unconstrained baseline);
    ``demonstration`` replaces it with a demonstration's segments (a segmentation, its dict
    or JSON text, a segments file's path, or with ``memory``, the name of a demonstrated task
    remembered there: :meth:`Memory.add_demonstration`). ``Plan.relocation`` says what was
    kept, and the hand's largest turn.
    ``physics``: the physics gate (needs the ``physics`` extra; docs/physics.md). ``"check"``:
    a solved plan is checked quasi-statically at its own timing before it is returned
    (``Plan.physics`` holds the summary; ``passes`` False when it fails); ``"slow"``: a plan
    that fails is slowed (``Plan.slowed``) until it passes, or returned failing when no
    slowdown can help (statically unbalanced).

    Returns a :class:`Plan`; an unreachable or infeasible task is a status, not an exception.
    """
    merged: Dict[str, Any] = dict(settings or {})
    for k, v in more_settings.items():
        if k in merged and merged[k] != v:
            raise InvalidArgumentError(f"{k}: given twice, as {merged[k]!r} in settings and {v!r} as a keyword")
        merged[k] = v
    if seed is None:  # not "a random seed": the same seed gives the same plan
        raise InvalidArgumentError("seed: expected a whole number >= 0, got None")
    for k in ("seed", "time_limit"):
        if k in merged:
            raise InvalidArgumentError(f"{k}: pass it as plan(..., {k}=...), not in settings")
    if physics not in (None, "check", "slow"):
        raise InvalidArgumentError(f"physics: {physics!r} is not one of None, 'check', 'slow'")
    if retrieval not in ("similarity", "start_goal", "none"):
        raise InvalidArgumentError(f"retrieval: {retrieval!r} is not one of similarity, start_goal, none")
    if physics is not None and "dynamic_gait" not in merged:
        # The gate checks the plan as an open-loop replay executes it; the dynamic gait needs
        # a balance stabilizer that such a replay lacks (docs/physics.md): walk statically.
        merged["dynamic_gait"] = False
    if learn and memory is None:
        raise InvalidArgumentError("learn: learning needs a memory (plan(..., memory=ms.Memory(path), learn=True))")
    relocation = scene.relocation if task is None and isinstance(scene, Scene) else None
    segments = None
    if relocation is not None:
        if learn or (memory is not None and demonstration is None):
            raise InvalidArgumentError(
                "memory: a relocation is guided by a demonstration's segments (the scene's constraint, or "
                "plan(..., memory=mem, demonstration=NAME) for one the memory remembers), not by remembered reaches"
            )
        from .memory import checked_segments

        if demonstration is not None:
            label = str(demonstration) if isinstance(demonstration, (str, os.PathLike)) else "(given)"
            if memory is not None and isinstance(demonstration, str):
                label = f"{memory.path}:{demonstration}"
                demonstration = memory.demonstration(demonstration)
            segments, _ = checked_segments(demonstration, "demonstration")
        elif carry is None and relocation["constraint"] == "demonstration":
            # The scene's segments file, read here so that its errors name it and its field.
            label = relocation["demonstration"]
            segments, _ = checked_segments(Path(label), named_by="the scene's task.constraint.demonstration")
    elif carry is not None or demonstration is not None:
        what = "carry" if carry is not None else "demonstration"
        raise InvalidArgumentError(f"{what}: only a relocation (a scene whose [task] has kind = \"relocate\") takes a carry constraint or a demonstration")
    guide = None
    if memory is not None and retrieval != "none":
        from .learning import guide_of, query

        guide = guide_of(query(memory, h, scene, task, q=q, skills=skills, retrieval=retrieval))
    result = _native._plan(
        h, scene, q=q, seed=seed, time_limit=time_limit, settings=merged or None, progress=progress, constraints=constraints,
        skills=None if skills is None else list(skills), planner=planner, guide=None if guide is None else guide.record_json,
        learn=learn, **({} if carry is None else {"carry": carry}), **({} if segments is None else {"segments": segments}), **_task_args(task)
    )
    out = Plan._from_result(result, h, scene, dict(result.task), seed)
    if relocation is not None:
        out._data["relocation"] = _relocation_summary(out, h, relocation, carry, None if segments is None else label)
    out._data["guided_by"] = None if guide is None else guide.as_dict()
    if guide is not None:
        path, attractors = _native._placed_path(guide.record_json, np.asarray(result.start))
        out._data["guided_by"].update(path=path.tolist(), attractors=attractors.tolist())
    if learn and result.record is not None:
        out._data["memory_id"] = memory.add(json.loads(result.record))
    if physics is not None and out.solved:
        from .physics import gate

        out = gate(out, slow=physics == "slow")
    return out


def _relocation_summary(plan: "Plan", h: Humanoid, relocation: Dict[str, Any], carry: Optional[str], segments: Optional[str]) -> Dict[str, Any]:
    """What a relocation plan kept: the constraint, the object, and the palm's largest turn
    away from its start orientation (degrees, over the trajectory at 100 fps): the held
    object's tilt when the constraint holds the orientation."""
    out: Dict[str, Any] = {
        "hand": relocation["hand"],
        "constraint": carry or ("demonstration" if segments is not None else relocation["constraint"]),
        "demonstration": None if carry else (segments if segments is not None else relocation.get("demonstration")),
        "object": None if relocation["object"] is None else relocation["object"]["name"],
        "max_turn_deg": None,
    }
    if plan.solved:
        frame = "right_hand" if relocation["hand"] == "right" else "left_hand"
        R = h.fk_batch(plan.trajectory(fps=100.0).Q, frames=[frame])[:, 0, :3, :3]
        c = (np.einsum("ij,nij->n", R[0], R) - 1.0) / 2.0  # cos of each sample's turn from the first
        out["max_turn_deg"] = float(np.degrees(np.arccos(np.clip(c, -1.0, 1.0))).max())
    return out


class Plan:
    """A planned motion: ``status``, the skill sequence ``skills``, ``trajectory(fps)``,
    ``stats``, ``settings``; ``save(path)`` / ``Plan.load(path)``; ``show()`` opens the viewer.
    """

    def __init__(self, data: Dict[str, Any], humanoid: Optional[Humanoid] = None, scene: Optional[Scene] = None, result=None):
        self._data = data
        self._h = humanoid
        self._scene = scene
        self._result = result
        # The plan file it was read from (Plan.load): errors found later name it too.
        self._path: Optional[Path] = None

    @classmethod
    def _from_result(cls, result, h: Humanoid, scene: Scene, task: Dict[str, Any], seed: int) -> "Plan":
        data = {
            "format": PLAN_FORMAT,
            "multiskill_version": _native.__version__,
            "model": {
                "name": h.name,
                "source": h.source,
                "urdf": h.urdf_path,
                "limbs": h.limbs_path,
                "nq": h.nq,
                "joint_names": list(h.joint_names),
            },
            "scene": {"path": scene.path, "name": scene.name},
            "task": task,
            "seed": seed,
            "settings": dict(result.settings),
            "status": result.status,
            "start_reason": result.start_reason,
            "skills": [dict(s) for s in result.skills],
            "stats": dict(result.stats),
            "duration": result.duration,
            "start": [float(v) for v in result.start],
            "rrt_edges": np.asarray(result.rrt_edges).tolist(),
        }
        return cls(data, h, scene, result)

    # --- what the plan says ---------------------------------------------------------------

    @property
    def status(self) -> str:
        """``"solved"``, ``"timed_out"``, ``"expansion_limit"``, ``"cancelled"``,
        ``"infeasible_start"``, ``"target_never_in_range"``, ``"orientation_out_of_reach"``
        or ``"exhausted"`` (``_native.STATUS_CODES``)."""
        return self._data["status"]

    @property
    def solved(self) -> bool:
        return self.status == "solved"

    @property
    def skills(self) -> List[Dict[str, Any]]:
        """The skill sequence: skill, param, start_time, duration, length, mode_before, mode_after."""
        return [dict(s) for s in self._data["skills"]]

    @property
    def stats(self) -> Dict[str, Any]:
        return dict(self._data["stats"])

    @property
    def settings(self) -> Dict[str, Any]:
        return dict(self._data["settings"])

    @property
    def relocation(self) -> Optional[Dict[str, Any]]:
        """For a relocation (a scene whose ``[task]`` is ``kind = "relocate"``): the hand,
        the constraint kept (its keyword; ``demonstration``: the segments file), the held
        object's name, and ``max_turn_deg``, the palm's largest turn from its start
        orientation over the motion (None unless solved); else None."""
        r = self._data.get("relocation")
        return None if r is None else dict(r)

    @property
    def guided_by(self) -> Optional[Dict[str, Any]]:
        """The remembered task whose attractors guided the reaching search (planned with a
        memory): its id, distance and terms, blocked segments, scene and seed, and its palm
        ``path`` and ``attractors`` placed here (world, m); else None."""
        g = self._data.get("guided_by")
        return None if g is None else dict(g)

    @property
    def memory_id(self) -> Optional[int]:
        """The id of this plan's record in the memory it was learned into, else None."""
        return self._data.get("memory_id")

    @property
    def duration(self) -> float:
        return float(self._data["duration"])

    @property
    def time_scale(self) -> float:
        """How many times slower than planned this plan plays (``slowed``); 1 as planned."""
        return float(self._data.get("time_scale", 1.0))

    @property
    def physics(self) -> Optional[Dict[str, Any]]:
        """The physics gate's summary (``ms.plan(..., physics=...)``), else None."""
        p = self._data.get("physics")
        return None if p is None else dict(p)

    def slowed(self, factor: float) -> "Plan":
        """The same plan played ``factor`` times slower: its duration, skill times and
        trajectory times × factor (velocities ÷ factor, accelerations ÷ factor²)."""
        if isinstance(factor, bool) or not isinstance(factor, (int, float)) or not (0 < factor < math.inf):
            raise InvalidArgumentError(f"factor: expected a finite number > 0, got {factor!r}")
        d = dict(self._data)
        d["duration"] = self.duration * factor
        d["time_scale"] = self.time_scale * factor
        d["skills"] = [dict(s, start_time=s["start_time"] * factor, duration=s["duration"] * factor) for s in self._data["skills"]]
        d.pop("physics", None)  # a check of the old timing says nothing of the new
        if "trajectory" in d:
            tr = dict(d["trajectory"])
            tr["times"] = [t * factor for t in tr["times"]]
            tr["fps"] = tr["fps"] / factor
            # A dynamic walk's zero-moment points hold at its own timing only.
            tr.pop("zmp", None)
            d["trajectory"] = tr
        return Plan(d, self._h, self._scene, self._result)

    @property
    def task(self) -> Dict[str, Any]:
        return dict(self._data["task"])

    @property
    def rrt_edges(self) -> np.ndarray:
        """The solving reach search's RRT trees as palm segments, (n, 2, 3) (Fig. 8d)."""
        return np.asarray(self._data.get("rrt_edges", []), dtype=float).reshape(-1, 2, 3)  # optional in a file

    @property
    def humanoid(self) -> Humanoid:
        if self._h is None:
            m = self._data["model"]
            if self._path is None:
                self._h = _load_model(m)
            else:
                # A loaded plan's model is found only now: its errors name the plan file.
                try:
                    h = _load_model(m)
                except MultiskillError as e:
                    raise _parse_error(self._path, "model.source", f"cannot load {m['source']!r}: {e}") from None
                if h.nq != m["nq"] or list(h.joint_names) != m["joint_names"]:
                    raise _parse_error(self._path, "model.joint_names", f"do not match the model {m['source']!r} (nq {h.nq}, joints {', '.join(h.joint_names[:3])}, ...)")
                self._h = h
        return self._h

    @property
    def scene(self) -> Optional[Scene]:
        if self._scene is None and self._data["scene"].get("path"):
            try:
                self._scene = Scene.load(self._data["scene"]["path"])
            except MultiskillError as e:
                if self._path is None:
                    raise
                raise _parse_error(self._path, "scene.path", f"cannot load the scene: {e}") from None
        return self._scene

    def trajectory(self, fps: float = 60.0) -> Trajectory:
        """The whole-body motion sampled at ``fps``, with the skill list attached. Only a
        solved plan has one: for any other status this raises :class:`InvalidArgumentError`
        (the status and ``stats`` say what happened)."""
        if not self.solved:
            raise InvalidArgumentError(f"trajectory: the plan is not solved (status {self.status!r}): it has no trajectory")
        _check_fps(fps, self.duration if self.solved else 0.0)
        skills = self.skills  # the same dicts as Plan.skills
        if self._result is not None:
            # The motions sampled in their own clock, then stretched by the time scale.
            scale = self.time_scale
            _check_fps(fps * scale, self.duration / scale)
            times, Q = self._result.trajectory(fps * scale)
            times = np.asarray(times) * scale
        else:
            tr = self._data["trajectory"]  # a loaded solved plan has one (_check_plan)
            try:
                stored = Trajectory(self.humanoid, tr["times"], tr["q"], skills=skills)
            except InvalidArgumentError as e:
                if self._path is None:
                    raise
                raise _parse_error(self._path, "trajectory.q", str(e)) from None
            return stored if abs(float(tr["fps"]) - fps) < 1e-12 else stored.sample(fps)
        if len(times) < 2:  # a zero-length plan: hold the start for one frame
            times = np.array([0.0, 1.0 / fps])
            Q = np.vstack([Q[:1], Q[:1]])
        return Trajectory(self.humanoid, times, Q, skills=skills)

    def recheck(self, resolution_m: float = 0.005, resolution_deg: float = 0.5) -> Optional[str]:
        """Re-validates the planned motions (live plans) or the stored trajectory's samples
        (loaded plans): None if valid, else the first failure (None for an unsolved plan:
        no motion to check)."""
        if not self.solved:
            return None
        if self._result is not None:
            return self._result.recheck(self.humanoid, self.scene, resolution_m, resolution_deg)
        traj = self.trajectory()
        # A dynamic walk's samples are balanced by the zero-moment point the file stores for
        # them (`trajectory.zmp`, docs/plan-format.md), which the check then tests instead of
        # the centre of mass.
        zmp = self._data["trajectory"].get("zmp") or [None] * len(traj.Q)
        for i, (t, q) in enumerate(zip(traj.times, traj.Q)):
            r = self.scene.check(self.humanoid, q, balance_point=zmp[i])
            if not r.valid:
                return f"sample {i} (t = {t:.3f} s): {r.reason}"
        return None

    # --- files ------------------------------------------------------------------------------

    def quality(self, fps: float = 100.0) -> Dict[str, Any]:
        """How natural the motion is: final mode, trunk lean while stepping, swing-foot slide,
        steps (``multiskill.quality``; docs/walking.md)."""
        from .quality import plan_quality

        return plan_quality(self, fps=fps)

    def to_dict(self, fps: float = 60.0) -> Dict[str, Any]:
        """The plan file's contents; a trajectory (at ``fps``) only when the plan is solved."""
        d = dict(self._data)
        d.pop("trajectory", None)
        if self.solved:
            traj = self.trajectory(fps)
            d["trajectory"] = {"fps": fps, "times": traj.times.tolist(), "q": traj.Q.tolist()}
            zmp = self._balance_points(fps)
            if zmp is not None:
                d["trajectory"]["zmp"] = zmp
        return d

    def _balance_points(self, fps: float) -> Optional[List[Optional[List[float]]]]:
        """Per sample of ``trajectory(fps)``: the zero-moment point balance was checked at
        (a dynamic walk's), else None; None when no sample has one (or they are not known at
        this rate, or the plan is slowed: they hold at its own timing)."""
        if self.time_scale != 1.0:
            return None
        if self._result is not None:
            zmp = [None if p is None else [float(p[0]), float(p[1])] for p in self._result.balance_points(fps)]
        else:
            tr = self._data.get("trajectory") or {}
            zmp = tr.get("zmp") if abs(float(tr.get("fps", 0.0)) - fps) < 1e-12 else None
        return zmp if zmp is not None and any(p is not None for p in zmp) else None

    def save(self, path: PathLike, fps: float = 60.0) -> None:
        """Writes the plan file (JSON, format ``multiskill.plan/1``) with the trajectory at ``fps``."""
        p = Path(path)
        try:
            p.write_text(json.dumps(self.to_dict(fps), indent=1))
        except OSError as e:
            raise FileError(f"{p}: cannot write: {e}") from e

    @classmethod
    def load(cls, path: PathLike) -> "Plan":
        """Reads a plan file; every field is checked and a bad one named."""
        if not isinstance(path, (str, os.PathLike)):
            raise InvalidArgumentError(f"path: expected a path, got {type(path).__name__}")
        p = Path(path)
        try:
            raw = p.read_bytes()
        except OSError as e:
            raise FileError(f"{p}: cannot read: {e}") from e
        try:
            text = raw.decode("utf-8")
        except UnicodeDecodeError as e:
            line = raw[: e.start].count(b"\n") + 1
            raise _parse_error(p, f"line {line}", f"not UTF-8 (byte {e.start}: {raw[e.start:e.start + 1]!r})") from None
        try:
            data = json.loads(text)
        except json.JSONDecodeError as e:
            raise _parse_error(p, "json", f"not JSON: {e}") from e
        _check_plan(p, data)
        plan = cls(data)
        plan._path = p
        return plan

    def show(self, block: bool = False, port: Optional[int] = None, **kwargs: Any):
        """Opens the 3-D viewer on the plan, with its RRT trees, prints the URL and returns the
        running viewer (``.url``, ``.port``; ``.close()`` stops it). An unsolved plan shows the
        scene and no motion. As viser does, it does not block: ``block=True`` serves until
        Ctrl-C. ``port``: None takes a free one. Other keyword arguments (``host``, ``title``)
        go to :func:`multiskill.viewer.show`."""
        from . import viewer

        v = viewer.show(self.humanoid, self.scene, self.trajectory() if self.solved else None, block=False, port=port, **kwargs)
        edges = self.rrt_edges
        if len(edges) and hasattr(v, "add_tree"):
            nodes = edges.reshape(-1, 3)
            v.add_tree("rrt", nodes, [(2 * i, 2 * i + 1) for i in range(len(edges))])
        g = self.guided_by
        if g is not None and hasattr(v, "add_attractors"):
            # The remembered task that guided the search: its path and attractors in gray (Fig. 14).
            path = np.asarray(g["path"], dtype=float).reshape(-1, 3)
            v.add_tree("remembered", path, [(i, i + 1) for i in range(len(path) - 1)], color=(150, 150, 150))
            v.add_attractors("remembered", g["attractors"], color=(150, 150, 150))
            v.set_note(f"guided by remembered task {g['id']} ({g.get('scene') or 'no scene'}), distance {g['distance']:.3f} m")
        if block:
            v.wait()
        return v

    def __repr__(self) -> str:
        seq = " → ".join(s["skill"] for s in self._data["skills"]) or "-"
        return f"<Plan {self.status} {self.duration:.2f}s: {seq}>"


def _parse_error(path: Path, field: str, message: str) -> ParseError:
    e = ParseError(f"{path}: {field}: {message}")
    e.path, e.field = str(path), field
    return e


def _check_plan(path: Path, d: Any) -> None:
    """Checks a plan file's fields (names the first bad one)."""
    if not isinstance(d, dict):
        raise _parse_error(path, "(top level)", "expected a JSON object")
    if d.get("format") != PLAN_FORMAT:
        raise _parse_error(path, "format", f"is {d.get('format')!r}, expected {PLAN_FORMAT!r}")
    need = {"model": dict, "scene": dict, "task": dict, "settings": dict, "status": str, "skills": list, "stats": dict, "duration": (int, float), "start": list}
    for k, t in need.items():
        if k not in d:
            raise _parse_error(path, k, "missing")
        if not isinstance(d[k], t):
            raise _parse_error(path, k, f"expected {t if isinstance(t, type) else 'a number'}")
    if d["status"] not in _native.STATUS_CODES:
        raise _parse_error(path, "status", f"is {d['status']!r}, expected one of {', '.join(_native.STATUS_CODES)}")
    for k in ("source", "nq", "joint_names"):
        if k not in d["model"]:
            raise _parse_error(path, f"model.{k}", "missing")
    m = d["model"]
    if not isinstance(m["source"], str):
        raise _parse_error(path, "model.source", f"expected a string, got {_json_type(m['source'])}")
    if not m["source"].startswith(("builtin:", "robot:")):
        for k in ("urdf", "limbs"):
            if not isinstance(m.get(k), str):
                raise _parse_error(path, f"model.{k}", "expected the file's path (a string) for a model loaded from files")
    nq = m["nq"]
    if not _is_int(nq) or nq < 7:
        raise _parse_error(path, "model.nq", f"expected a whole number >= 7, got {nq!r}")
    names = m["joint_names"]
    if not isinstance(names, list) or not all(isinstance(n, str) for n in names):
        raise _parse_error(path, "model.joint_names", "expected a list of strings")
    if len(names) != nq - 7:
        raise _parse_error(path, "model.joint_names", f"has {len(names)} names, but nq = {nq} means {nq - 7} joints")
    if not _numbers(d["start"], nq):
        raise _parse_error(path, "start", f"expected {nq} finite numbers")
    if not (_is_number(d["duration"]) and 0 <= d["duration"] < math.inf):
        raise _parse_error(path, "duration", f"expected a finite number >= 0, got {d['duration']!r}")
    for i, s in enumerate(d["skills"]):
        for k in ("skill", "param", "start_time", "duration", "mode_before", "mode_after"):
            if not isinstance(s, dict) or k not in s:
                raise _parse_error(path, f"skills[{i}].{k}", "missing")
        for k in ("skill", "mode_before", "mode_after"):
            if not isinstance(s[k], str):
                raise _parse_error(path, f"skills[{i}].{k}", f"expected a string, got {_json_type(s[k])}")
        for k in ("start_time", "duration"):
            if not (_is_number(s[k]) and s[k] >= 0):
                raise _parse_error(path, f"skills[{i}].{k}", f"expected a finite number >= 0 (seconds), got {s[k]!r}")
        # A parameter may hold NaN: a carry's free orbit angle is written so.
        param = s["param"]
        if not (_is_real(param) or (isinstance(param, list) and all(_is_real(x) for x in param))):
            raise _parse_error(path, f"skills[{i}].param", "expected a number or a list of numbers")
    edges = d.get("rrt_edges", [])
    if not isinstance(edges, list) or not all(isinstance(e, list) and len(e) == 2 and all(_numbers(p, 3) for p in e) for e in edges):
        raise _parse_error(path, "rrt_edges", "expected a list of segments [[x, y, z], [x, y, z]]")
    for k in ("guided_by", "relocation"):
        if d.get(k) is not None and not isinstance(d[k], dict):
            raise _parse_error(path, k, f"expected an object or null, got {_json_type(d[k])}")
    tr = d.get("trajectory")
    # The trajectory is there exactly when the plan is solved (docs/plan-format.md).
    if d["status"] == "solved" and tr is None:
        raise _parse_error(path, "trajectory", "missing (a solved plan has one)")
    if d["status"] != "solved" and tr is not None:
        raise _parse_error(path, "trajectory", f"present, but the plan is not solved (status {d['status']!r})")
    if tr is not None:
        if not isinstance(tr, dict) or not {"fps", "times", "q"} <= set(tr):
            raise _parse_error(path, "trajectory", "needs fps, times and q")
        fps = tr["fps"]
        if not (_is_number(fps) and 0 < fps <= _native.MAX_FPS):
            raise _parse_error(path, "trajectory.fps", f"expected a number in (0, {_native.MAX_FPS:g}], got {fps!r}")
        times = tr["times"]
        if not isinstance(times, list) or len(times) < 2 or not _numbers(times, len(times)):
            raise _parse_error(path, "trajectory.times", "expected a list of at least two finite numbers")
        if any(b <= a for a, b in zip(times, times[1:])):
            raise _parse_error(path, "trajectory.times", "must increase")
        # The samples span the plan: from 0 to its duration (a zero-length plan holds its
        # start for one frame, 1 / fps).
        if abs(times[0]) > 1e-9 or abs(times[-1] - d["duration"]) > 1.0 / fps + 1e-6:
            raise _parse_error(path, "trajectory.times", f"must run from 0 to the duration ({d['duration']:g} s), got {times[0]:g} to {times[-1]:g}")
        rows = tr["q"]
        if not isinstance(rows, list) or len(rows) != len(times) or not all(_numbers(row, nq) for row in rows):
            raise _parse_error(path, "trajectory.q", f"expected one row of {nq} finite numbers per time ({len(times)} rows)")
        zmp = tr.get("zmp")
        if zmp is not None and (not isinstance(zmp, list) or len(zmp) != len(times) or not all(p is None or _numbers(p, 2) for p in zmp)):
            raise _parse_error(path, "trajectory.zmp", f"expected one entry per time ({len(times)}), each null or two finite numbers [x, y]")
        for i, row in enumerate(rows):
            # A written plan's root quaternions are unit to ~1e-12; one that is not was edited
            # or corrupted, and would be normalised quietly downstream.
            norm = math.sqrt(sum(x * x for x in row[3:7]))
            if abs(norm - 1.0) > 1e-6:
                raise _parse_error(path, f"trajectory.q[{i}]", f"the root quaternion q[3:7] has norm {norm:.9f}, not 1")


def _is_int(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _is_real(v: Any) -> bool:
    """A JSON number, NaN included (not a bool)."""
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _numbers(v: Any, n: int) -> bool:
    """``v`` a list of ``n`` finite numbers."""
    return isinstance(v, list) and len(v) == n and all(_is_number(x) for x in v)


def _json_type(v: Any) -> str:
    return "null" if v is None else type(v).__name__


def _load_model(m: Dict[str, Any]) -> Humanoid:
    src = m["source"]
    if src.startswith("builtin:"):
        return Humanoid.builtin(src.split(":", 1)[1])
    if src.startswith("robot:"):
        return Humanoid.robot(src.split(":", 1)[1])
    return Humanoid.from_files(m["urdf"], m["limbs"])
