"""``multiskill.Scene``: the native scene plus Python-friendly views and model loading."""

from __future__ import annotations

import os
import re
from dataclasses import dataclass, field
from typing import Any, Dict, List, Optional, Union

import numpy as np

from ._humanoid import Humanoid
from ._native import DEFAULT_TOLERANCE
from ._native import Scene as _NativeScene
from .errors import InvalidArgumentError, ParseError

__all__ = ["Scene", "Obstacle", "Task", "DEFAULT_TOLERANCE"]

PathLike = Union[str, "os.PathLike[str]"]


@dataclass(frozen=True, eq=False)
class Obstacle:
    """One obstacle of a scene.

    ``shape`` is ``"box"``, ``"sphere"``, ``"capsule"``, ``"cylinder"`` or ``"mesh"``;
    ``pose`` its (4, 4) world pose (capsule and cylinder axes along its local z);
    ``params`` the shape's parameters: ``size`` (full extents, (3,)) for a box, ``radius``,
    ``length`` (the straight part) for capsules and cylinders, ``vertices`` ((m, 3), the
    convex hull's, already scaled), ``file`` and ``scale`` for a mesh.
    """

    name: str
    shape: str
    pose: np.ndarray
    params: Dict[str, Any] = field(default_factory=dict)

    @property
    def position(self) -> np.ndarray:
        """The obstacle's centre in the world, (3,)."""
        return self.pose[:3, 3].copy()

    def __repr__(self) -> str:
        p = ", ".join(f"{k}={_short(v)}" for k, v in self.params.items() if k != "vertices")
        return f"Obstacle({self.name!r}, {self.shape}, position={_short(self.position)}{', ' + p if p else ''})"


_HANDS = ("left", "right", "either")


@dataclass(frozen=True, eq=False)
class Task:
    """A reaching task: ``hand`` (``"left"``, ``"right"``, ``"either"``), ``target`` palm
    position (3,) in the world, ``tolerance`` (metres; by default :data:`DEFAULT_TOLERANCE`,
    5 mm, as a scene's ``[task]``) and an optional hand ``orientation`` ((3, 3) rotation
    matrix, world frame).

        >>> import multiskill as ms
        >>> ms.Task(hand="right", target=[0.4, -0.2, 1.1]).tolerance == ms.DEFAULT_TOLERANCE
        True
    """

    hand: str
    target: np.ndarray
    tolerance: float = DEFAULT_TOLERANCE
    orientation: Optional[np.ndarray] = None

    def __post_init__(self) -> None:
        # Checked here so that a bad task is named where it is made, not inside the planner.
        if self.hand not in _HANDS:
            raise InvalidArgumentError(f"hand: {self.hand!r} is not one of {', '.join(_HANDS)}")
        try:
            t = np.array(self.target, dtype=float)
        except (TypeError, ValueError):
            raise InvalidArgumentError(f"target: expected 3 numbers [x, y, z], got {self.target!r}") from None
        if t.shape != (3,) or not np.all(np.isfinite(t)):
            raise InvalidArgumentError(f"target: expected 3 finite numbers [x, y, z], got {self.target!r}")
        try:
            tol = float(self.tolerance)
        except (TypeError, ValueError):
            raise InvalidArgumentError(f"tolerance: expected a number of metres, got {self.tolerance!r}") from None
        if not (np.isfinite(tol) and tol > 0):
            raise InvalidArgumentError(f"tolerance: must be a finite number > 0 (metres), got {self.tolerance!r}")
        o = None
        if self.orientation is not None:
            o = np.array(self.orientation, dtype=float)
            if o.shape != (3, 3) or not np.allclose(o @ o.T, np.eye(3), atol=1e-6) or np.linalg.det(o) < 0:
                raise InvalidArgumentError("orientation: expected a (3, 3) rotation matrix")
            o.setflags(write=False)
        t.setflags(write=False)
        object.__setattr__(self, "target", t)
        object.__setattr__(self, "tolerance", tol)
        object.__setattr__(self, "orientation", o)

    def __repr__(self) -> str:
        o = "" if self.orientation is None else ", with orientation"
        return f"Task({self.hand} hand to {_short(self.target)}, tolerance={self.tolerance:g} m{o})"


def _read_quietly(path: Optional[str]) -> Optional[str]:
    """A scene file's text for a message's line number, or None (the core read it already)."""
    try:
        return None if path is None else open(path, encoding="utf-8").read()
    except (OSError, UnicodeError):
        return None


def _model_line(text: Optional[str]) -> Optional[int]:
    """The line of ``model = ...`` under ``[humanoid]`` in scene text, if found."""
    if text is None:
        return None
    in_humanoid = False
    for i, line in enumerate(text.splitlines(), 1):
        stripped = line.strip()
        if stripped.startswith("["):
            in_humanoid = stripped.split("#", 1)[0].strip() == "[humanoid]"
        elif in_humanoid and re.match(r"model\s*=", stripped):
            return i
    return None


def _short(v: Any) -> str:
    if isinstance(v, np.ndarray):
        return "[" + ", ".join(f"{x:.4g}" for x in v.ravel()) + "]"
    return repr(v)


class Scene(_NativeScene):
    """A scene: the floor (z = 0), named obstacles, where the humanoid stands, the task.

    ::

        scene = Scene.load("examples/reach.toml")
        h = scene.load_humanoid()
        q = scene.start(h)                 # standing at the scene's placement
        r = scene.check(h, q)              # r.valid, r.reason, r.kind, r.details
    """

    def __init__(self, *, path: Optional[PathLike] = None, text: Optional[str] = None, name_path: Optional[PathLike] = None) -> None:
        # The core keeps a model name it does not know for this package to resolve; one that
        # is neither built in nor a known robot is the file's error, named here (issue #19:
        # it loaded, and failed later naming neither the file nor the field).
        p = self.placement
        name = None if p is None else p["model"].get("name")
        if name is not None:
            from ._robots import ROBOTS

            if name not in ROBOTS:
                where = self.path or "<string>"
                known = ", ".join(list(Humanoid.builtin_models) + sorted(ROBOTS))
                line = _model_line(text if text is not None else _read_quietly(self.path))
                at = f" (line {line})" if line else ""
                raise ParseError(
                    f"{where}: humanoid.model: unknown model {name!r} (built-in models and known robots: {known}; "
                    f"or a table {{ urdf = \"...\", limbs = \"...\" }}){at}",
                    path=where,
                    field="humanoid.model",
                )

    @property
    def obstacles(self) -> List[Obstacle]:
        """The obstacles, in file order."""
        out = []
        for d in self.obstacle_dicts:
            d = dict(d)
            out.append(Obstacle(name=d.pop("name"), shape=d.pop("shape"), pose=d.pop("pose"), params=d))
        return out

    @property
    def task(self) -> Optional[Task]:
        """The task, or None."""
        d = self.task_dict
        if d is None:
            return None
        return Task(hand=d["hand"], target=d["target"], tolerance=d["tolerance"], orientation=d["orientation"])

    @property
    def relocation(self) -> Optional[Dict[str, Any]]:
        """The relocation task (``[task] kind = "relocate"``, docs/scene-format.md): hand,
        ``from`` (the palm's 4×4 world pose holding the object), ``to`` (its target position),
        ``to_orientation`` (3×3 or None), ``constraint`` (keyword), ``object`` (its shape, its
        ``pose`` the grip in the palm frame, or None); None for a reaching task."""
        d = self.relocation_dict
        return None if d is None else dict(d)

    def load_humanoid(self, default: Optional[str] = None) -> Humanoid:
        """The humanoid the scene names: a built-in model, a robot from its pip package
        (``model = "romeo"``), or ``{ urdf = ..., limbs = ... }`` files.

        If the scene names none, loads ``default`` (a model name, e.g. ``"human"``) or raises
        :class:`~multiskill.errors.InvalidArgumentError` if that is None too.
        """
        p = self.placement
        if p is None:
            if default is None:
                where = self.path or "the scene"
                raise InvalidArgumentError(f"{where}: names no humanoid (add a [humanoid] table with `model`), and no default model was given")
            return Humanoid.load(default)
        m = p["model"]
        if "builtin" in m:
            return Humanoid.builtin(m["builtin"])
        if "name" in m:
            return Humanoid.robot(m["name"])
        return Humanoid.from_urdf(m["urdf"], m["limbs"])
