"""multiskill: whole-body humanoid motion planning by skill coordination.

After Kallmann & Jiang, "A Motion Planning Framework for Skill Coordination and Learning"
(2010). The planning core is Rust (``multiskill._native``); this package is its Python face.

    >>> import multiskill as ms
    >>> h = ms.Humanoid.builtin("human")
    >>> scene = ms.Scene.empty()
    >>> q = h.standing()
    >>> bool(scene.check(h, q)), h.mode(q)
    (True, 'ssff')

Configurations ``q`` are float arrays ``[x, y, z, qx, qy, qz, qw, joints...]`` of length
``h.nq``; modes are four letters [left foot, right foot, left hand, right hand], each ``s``
(support), ``f`` (free) or ``m`` (manipulating): ``"ssff"`` is standing.
"""

from __future__ import annotations

from . import batch, errors, export, learning, memory, models, robots, scenarios, skills, viewer
from ._humanoid import Humanoid
from ._native import BatchCheck, CheckResult, IkResult
from ._native import __version__ as __version__
from ._scene import DEFAULT_TOLERANCE, Obstacle, Scene, Task
from .trajectory import Trajectory
from .planning import Plan, plan
from .memory import Memory, validate_record
from .batch import Batch, BatchResult, Job, plan_many
from . import physics
from .physics import simulate
from .errors import (
    FileError,
    InternalError,
    InvalidArgumentError,
    MissingPackageError,
    ModelError,
    MultiskillError,
    ParseError,
    TaskMemoryError,
    TaskRecordError,
)

__all__ = [
    "__version__",
    # models and scenes
    "Humanoid",
    # planning
    "plan",
    "Plan",
    "plan_many",
    "Job",
    "Batch",
    "BatchResult",
    "Scene",
    "Obstacle",
    "Task",
    "DEFAULT_TOLERANCE",
    # learning
    "Memory",
    "validate_record",
    # motions
    "Trajectory",
    # physics (MuJoCo, the physics extra)
    "simulate",
    # inverse kinematics
    "IkResult",
    # validity
    "CheckResult",
    "BatchCheck",
    # errors
    "MultiskillError",
    "FileError",
    "ParseError",
    "ModelError",
    "InvalidArgumentError",
    "MissingPackageError",
    "InternalError",
    "TaskRecordError",
    "TaskMemoryError",
    # submodules
    "batch",
    "errors",
    "export",
    "learning",
    "memory",
    "models",
    "physics",
    "robots",
    "scenarios",
    "viewer",
]
