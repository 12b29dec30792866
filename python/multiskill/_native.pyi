# Type stubs for the Rust extension module multiskill._native (crates/multiskill-py).
# The public classes multiskill.Humanoid and multiskill.Scene subclass Humanoid and Scene
# here; CheckResult and BatchCheck are exported as they are.

import os
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple, TypeVar, Union

import numpy as np
import numpy.typing as npt

__version__: str
#: The hand-target tolerance of a task that gives none (scenes, ms.Task, ms.plan), metres.
DEFAULT_TOLERANCE: float
#: The hand-orientation tolerance of a task that gives none, degrees.
DEFAULT_ANGULAR_TOLERANCE_DEG: float
STATUS_CODES: List[str]
PLANNERS: List[str]

def _panic_for_tests(message: str) -> None:
    """Test hook: a Rust panic, which must surface as multiskill.errors.InternalError."""

def _build_profile() -> str:
    """Either "debug" or "release": whether the extension was built with debug assertions."""

_PathLike = Union[str, os.PathLike[str]]
_ArrayLike = npt.ArrayLike
_F64 = npt.NDArray[np.float64]
_H = TypeVar("_H", bound="Humanoid")
_S = TypeVar("_S", bound="Scene")

class Humanoid:
    """A humanoid model: kinematic tree, limits, masses, collision shapes and limb map.

    q = [x, y, z, qx, qy, qz, qw, joint_0, ...], length nq = 7 + joints.
    """

    builtin_models: List[str]
    def __new__(
        cls: type[_H], *, builtin: Optional[str] = None, urdf: Optional[_PathLike] = None, limbs: Optional[_PathLike] = None
    ) -> _H: ...
    @classmethod
    def builtin(cls: type[_H], name: str) -> _H: ...
    @classmethod
    def from_files(cls: type[_H], urdf: _PathLike, limbs: _PathLike) -> _H: ...
    @property
    def name(self) -> str: ...
    @property
    def source(self) -> str: ...
    @property
    def urdf_path(self) -> Optional[str]: ...
    @property
    def limbs_path(self) -> Optional[str]: ...
    @property
    def dof(self) -> int: ...
    @property
    def nq(self) -> int: ...
    @property
    def joint_names(self) -> List[str]: ...
    @property
    def frame_names(self) -> List[str]: ...
    @property
    def limb_names(self) -> List[str]: ...
    @property
    def total_mass(self) -> float: ...
    def standing(self) -> _F64:
        """(nq,) the default standing configuration (feet flat on z = 0)."""
    def standing_at(self, x: float, y: float, yaw: float = 0.0) -> _F64:
        """(nq,) the standing configuration at (x, y) on the floor, turned by yaw radians."""
    def fk(self, q: _ArrayLike) -> Dict[str, _F64]:
        """{frame name: (4, 4) world pose} for every frame."""
    def frame_pose(self, name: str, q: _ArrayLike) -> _F64:
        """(4, 4) world pose of one frame."""
    def fk_batch(self, Q: _ArrayLike, frames: Optional[List[str]] = None) -> _F64:
        """(n, k, 4, 4) world poses of `frames` (default: all) for each row of Q (n, nq)."""
    def com(self, q: _ArrayLike) -> _F64:
        """(3,) whole-body centre of mass, world frame."""
    def com_batch(self, Q: _ArrayLike) -> _F64:
        """(n, 3) centre of mass for each row of Q."""
    def mode(self, q: _ArrayLike) -> str:
        """The "ssff"-style mode: [left foot, right foot, left hand, right hand]."""
    def joint_limits(self) -> Tuple[_F64, _F64]:
        """(lower, upper), each (nq,)."""
    def bodies(self) -> List[Dict[str, Any]]:
        """The merged tree's bodies, root first (body i > 0 moved by q[7 + i - 1]): name, parent,
        mass, com (3,) body frame, inertia (3, 3) about the COM in body axes, frames {name: (4, 4)
        T_body_frame}, joint (None for
        the root, else name, kind, origin (4, 4) T_parent_joint, axis (3,), lower, upper)."""
    def limb_joints(self, limb: str) -> List[int]:
        """Indices into q of the limb's joints, base to tip."""
    def limb_info(self, limb: str) -> Dict[str, Any]:
        """name, joints, q_indices, ik, base_frame, end_frame, balls, sole_size."""
    def limb_jacobian(self, limb: str, q: _ArrayLike) -> _F64:
        """(6, n) world-aligned Jacobian of the limb's end frame, rows [v; w]."""
    def collision_shapes(self) -> List[Dict[str, Any]]:
        """One dict per collision shape (the order self_collision_pairs indexes): index, link,
        body_frame (the URDF link whose frame the coordinates are in), origin, kind
        ("capsule": a, b (3,) body frame, radius; "convex": vertices (n, 3) / triangles (m, 3)
        in the shape frame or None, primitive None or {"type": "box" | "sphere" | "cylinder" |
        "capsule", ...}), placement (4, 4) T_body_shape, bound_center (3,), bound_radius."""
    def self_collision_pairs(self) -> List[Tuple[int, int]]:
        """(i, j) indices into collision_shapes(), i < j, checked for self-collision."""
    @property
    def skipped_self_pairs(self) -> List[Dict[str, Any]]:
        """Link pairs never checked for self-collision: links (a, b), reason ("adjacent" or
        "allowed": the limb map's collision.allow), overlapping (at the standing pose)."""

class CheckResult:
    """Validity of one configuration; truthy when valid."""

    @property
    def valid(self) -> bool: ...
    @property
    def reason(self) -> Optional[str]: ...
    @property
    def kind(self) -> Optional[str]: ...
    @property
    def details(self) -> Dict[str, Any]: ...
    @property
    def mode(self) -> Optional[str]: ...
    def to_dict(self) -> Dict[str, Any]: ...
    def __bool__(self) -> bool: ...

class BatchCheck:
    """Validity of a batch of configurations (Scene.check_batch)."""

    @property
    def valid(self) -> npt.NDArray[np.bool_]: ...
    @property
    def reasons(self) -> List[Optional[str]]: ...
    @property
    def kinds(self) -> List[Optional[str]]: ...
    @property
    def modes(self) -> List[Optional[str]]: ...
    @property
    def n_valid(self) -> int: ...
    def __len__(self) -> int: ...
    def __getitem__(self, i: int) -> CheckResult: ...

class Scene:
    """A scene: floor at z = 0, named obstacles, humanoid placement, task."""

    def __new__(cls: type[_S], *, path: Optional[_PathLike] = None, text: Optional[str] = None, name_path: Optional[_PathLike] = None) -> _S: ...
    @classmethod
    def load(cls: type[_S], path: _PathLike) -> _S: ...
    @classmethod
    def parse(cls: type[_S], text: str, path: Optional[_PathLike] = None) -> _S: ...
    @classmethod
    def empty(cls: type[_S]) -> _S: ...
    @property
    def name(self) -> Optional[str]: ...
    @property
    def path(self) -> Optional[str]: ...
    @property
    def floor(self) -> bool: ...
    @property
    def placement(self) -> Optional[Dict[str, Any]]:
        """{"model": {"builtin": n} | {"name": n} | {"urdf": p, "limbs": p}, "position": (x, y), "yaw": rad}."""
    @property
    def obstacle_dicts(self) -> List[Dict[str, Any]]: ...
    @property
    def task_dict(self) -> Optional[Dict[str, Any]]: ...
    @property
    def relocation_dict(self) -> Optional[Dict[str, Any]]: ...
    def start(self, humanoid: Humanoid) -> _F64:
        """(nq,) the humanoid standing at the scene's placement."""
    def check(
        self,
        humanoid: Humanoid,
        q: _ArrayLike,
        *,
        mode: Optional[str] = None,
        options: Optional[Dict[str, Union[bool, float]]] = None,
        balance_point: Optional[_ArrayLike] = None,
    ) -> CheckResult: ...
    def check_batch(
        self, humanoid: Humanoid, Q: _ArrayLike, *, mode: Optional[str] = None, options: Optional[Dict[str, Union[bool, float]]] = None,
        threads: Optional[int] = None,
    ) -> BatchCheck: ...
    def support_polygon(self, humanoid: Humanoid, q: _ArrayLike, *, mode: Optional[str] = None) -> Tuple[_F64, float]:
        """((m, 2) counter-clockwise support polygon, signed COM distance, positive inside)."""
    @staticmethod
    def default_options() -> Dict[str, Union[bool, float]]: ...

class IkResult:
    """The result of one IK solve; truthy when ok."""

    @property
    def ok(self) -> bool: ...
    @property
    def q(self) -> _F64:
        """The limb's joint values, in Humanoid.limb_joints(limb) order."""
    @property
    def q_full(self) -> _F64:
        """The seed configuration with the limb's joints replaced."""
    @property
    def psi(self) -> Optional[float]: ...
    @property
    def reason(self) -> Optional[str]: ...
    @property
    def kind(self) -> Optional[str]:
        """out_of_reach, joint_limit, no_feasible_orbit, did_not_converge, unsupported."""
    @property
    def details(self) -> Dict[str, Any]: ...
    @property
    def shortfall(self) -> float: ...
    @property
    def iterations(self) -> int: ...
    def __bool__(self) -> bool: ...

def _ik_solve(
    h: Humanoid,
    limb: str,
    target: _F64,
    psi: Optional[float] = None,
    seed_q: Optional[_ArrayLike] = None,
    aim: bool = False,
    strategy: str = "intervals",
    preferred_psi: float = 0.0,
    step: float = 0.05,
) -> IkResult: ...
def _ik_batch(
    h: Humanoid,
    limb: str,
    targets: _F64,
    seed_q: Optional[_ArrayLike] = None,
    aim: bool = False,
    strategy: str = "intervals",
    preferred_psi: float = 0.0,
    step: float = 0.05,
    threads: Optional[int] = None,
) -> Tuple[npt.NDArray[np.bool_], _F64, List[Optional[str]]]: ...
def _limb_target(h: Humanoid, limb: str, q: _ArrayLike) -> _F64: ...
def _orbit_intervals(h: Humanoid, limb: str, target: _F64, seed_q: Optional[_ArrayLike] = None) -> List[Tuple[float, float]]: ...
def _orbit_angle(h: Humanoid, limb: str, q: _ArrayLike) -> Optional[float]: ...

class Skill:
    """A skill: a controller with its own parameter space (multiskill.skills)."""

    def __new__(cls, kind: str, side: Optional[str] = None, settings: Optional[Dict[str, float]] = None) -> Skill: ...
    @staticmethod
    def reach(hand: str) -> Skill: ...
    @staticmethod
    def step(foot: str = "either") -> Skill: ...
    @staticmethod
    def balance() -> Skill: ...
    @property
    def settings(self) -> Dict[str, float]: ...
    @property
    def name(self) -> str: ...
    @property
    def kind(self) -> str:
        """"mobility" or "manipulation"."""
    @property
    def explorative(self) -> bool: ...
    @property
    def params(self) -> List[Dict[str, Any]]: ...
    def applicable(self, h: Humanoid, scene: Scene, q: _ArrayLike, mode: Optional[str] = None) -> bool: ...
    def sample(
        self, h: Humanoid, scene: Scene, q: _ArrayLike, n: int = 1, goal: Optional[Tuple[float, float, float]] = None, seed: int = 0, mode: Optional[str] = None
    ) -> _F64: ...
    def instantiate(
        self, h: Humanoid, scene: Scene, q: _ArrayLike, param: _ArrayLike, psi: Optional[float] = None, mode: Optional[str] = None
    ) -> Motion: ...

class Motion:
    """A motion on s in [0, 1] produced by a skill."""

    @property
    def produced(self) -> bool: ...
    @property
    def valid(self) -> bool: ...
    @property
    def reason(self) -> Optional[str]: ...
    @property
    def kind(self) -> Optional[str]: ...
    @property
    def failure_s(self) -> Optional[float]: ...
    @property
    def samples_checked(self) -> Optional[int]: ...
    @property
    def skill(self) -> str: ...
    @property
    def duration(self) -> float: ...
    @property
    def length(self) -> float: ...
    @property
    def start_mode(self) -> str: ...
    @property
    def end_mode(self) -> str: ...
    @property
    def param(self) -> _F64: ...
    @property
    def start(self) -> _F64: ...
    def eval(self, s: float) -> _F64: ...
    def sample(self, n: int) -> _F64: ...

class PlanResult:
    """The result of a planning run (multiskill.plan wraps it in a Plan)."""

    @property
    def status(self) -> str: ...
    @property
    def start_reason(self) -> Optional[str]: ...
    @property
    def skills(self) -> List[Dict[str, Any]]: ...
    @property
    def stats(self) -> Dict[str, Any]: ...
    @property
    def settings(self) -> Dict[str, Any]: ...
    @property
    def duration(self) -> float: ...
    @property
    def start(self) -> _F64: ...
    def trajectory(self, fps: float) -> Tuple[_F64, _F64]: ...
    def balance_points(self, fps: float) -> List[Optional[Tuple[float, float]]]: ...
    @property
    def rrt_edges(self) -> _F64: ...
    @property
    def task(self) -> Dict[str, Any]: ...
    @property
    def record(self) -> Optional[str]:
        """The task record (JSON) when planned with learn=True and solved, else None."""
    def recheck(self, h: Humanoid, scene: Scene, resolution_m: float = 0.005, resolution_deg: float = 0.5) -> Optional[str]: ...

def _plan(
    h: Humanoid,
    scene: Scene,
    q: Optional[_ArrayLike] = None,
    hand: Optional[str] = None,
    target: Optional[Tuple[float, float, float]] = None,
    tolerance: Optional[float] = None,
    orientation: Optional[Sequence[Sequence[float]]] = None,
    orientation_rpy_deg: Optional[Tuple[float, float, float]] = None,
    angular_tolerance_deg: Optional[float] = None,
    seed: int = 0,
    time_limit: float = 10.0,
    settings: Optional[Dict[str, Any]] = None,
    mode: Optional[str] = None,
    progress: Optional[Any] = None,
    constraints: Optional[Sequence[Callable[[_F64], Union[bool, str, None]]]] = None,
    skills: Optional[Sequence[Skill]] = None,
    planner: Optional[str] = None,
    guide: Optional[str] = None,
    learn: bool = False,
    carry: Optional[str] = None,
    segments: Optional[str] = None,
) -> PlanResult: ...

class TaskQuery:
    """One hand's query of a task for the task memory (multiskill.learning.query)."""

    @property
    def skill(self) -> str: ...
    @property
    def hand(self) -> str: ...
    @property
    def model_hash(self) -> str: ...
    @property
    def target(self) -> Tuple[float, float, float]: ...
    @property
    def radius(self) -> float: ...
    def key(self) -> Dict[str, Any]: ...
    def distances(self, candidates: Sequence[Any], h1: float = 1.0, h2: float = 1.0, rotation_length: float = 0.1) -> List[Tuple[float, float, float, float]]: ...
    def blocked(self, record: str) -> Optional[Tuple[int, int]]: ...

def _task_queries(
    h: Humanoid,
    scene: Scene,
    q: Optional[_ArrayLike] = None,
    hand: Optional[str] = None,
    target: Optional[Tuple[float, float, float]] = None,
    tolerance: Optional[float] = None,
    orientation: Optional[Sequence[Sequence[float]]] = None,
    orientation_rpy_deg: Optional[Tuple[float, float, float]] = None,
    angular_tolerance_deg: Optional[float] = None,
    mode: Optional[str] = None,
    skills: Optional[Sequence[Skill]] = None,
) -> List[TaskQuery]: ...
def _segment_by_lines(points: _ArrayLike, tolerance: float) -> List[int]: ...
def _check_record(record: str) -> str: ...
def _check_segments(text: str) -> List[str]: ...
def _placed_path(record: str, q: _ArrayLike) -> Tuple[_F64, _F64]: ...

def planner_settings() -> List[Dict[str, Any]]:
    """The planner settings' one declaration: name, kind, unit, doc, default."""

def parse_setting(name: str, text: str) -> Any:
    """A setting written as text (--set NAME=VALUE), checked against its declaration."""
