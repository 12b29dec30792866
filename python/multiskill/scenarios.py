"""``multiskill.scenarios``: families of reaching problems that need real search, and their
variations, for measuring learning (paper §4; issue 14).

A *family* is a base scene (``multiskill/families/<name>.toml``, shipped with the package) whose reach needs a real search
from scratch (a narrow opening the arm must pass), plus what may vary in it: which obstacles
move and by how much, where the target may go. Its generator draws *variations*, each a scene
``ms.plan`` takes::

    import multiskill as ms
    fam = ms.scenarios.family("window")
    h = fam.humanoid()
    base = fam.scene()
    for v in fam.variations(100, seed=1, kind="mixed"):
        plan = ms.plan(h, v.scene, seed=0)        # v.kind, v.changes say what changed

Kinds (docs/scenarios.md):

- ``"moved"``: the family's movable obstacles each moved by up to ``fam.move`` metres (a
  uniform draw in the ball of that radius);
- ``"added"``: a sphere of radius ``fam.added_radius`` put where the hand passed mid-reach in a
  solved plan (by default the family's reference plan, planned once from scratch);
- ``"target"``: the target moved, uniform in the family's target box;
- ``"placed"``: the whole scene moved and turned rigidly on the floor relative to the humanoid
  (the humanoid placed elsewhere, everything else carried with it);
- ``"mixed"``: each variation of one kind drawn with the weights :data:`MIXED`.

Every variation keeps the task solvable as far as cheap checks tell: the humanoid's start is
valid, the target is at least ``fam.clearance`` from every obstacle, and the reach's goal
posture (the arm's IK at the target, the posture the reach search grows its goal tree from)
is valid, which a short search of the planner itself tells (``max_expansions=64``, ``k1=1``). A draw that fails is drawn again, up to
``max_attempts`` times per variation, then :class:`~multiskill.errors.InvalidArgumentError`
says which check kept failing. The same seed gives the same variations.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple

import numpy as np

from ._humanoid import Humanoid
from ._scene import Scene
from .errors import FileError, InvalidArgumentError

__all__ = ["families", "family", "Family", "Variation", "KINDS", "MIXED", "FAMILIES_DIR", "scene_toml", "derive_family", "arm_measures"]

#: Where the families' base scenes live: in the package (python/multiskill/families/), so
#: that an installed multiskill has them.
FAMILIES_DIR = Path(__file__).resolve().parent / "families"

#: The variation kinds, in the order docs/scenarios.md describes them.
KINDS = ("moved", "added", "target", "placed", "mixed")

#: The mix of kinds in a ``"mixed"`` sequence (probabilities): the changes a memory must tell
#: apart or recognise, obstacles moved and targets moved most often.
MIXED: Dict[str, float] = {"moved": 0.3, "target": 0.3, "added": 0.2, "placed": 0.2}


@dataclass(frozen=True)
class Family:
    """A family of reaching problems: a base scene and what its variations may change.

    ``move``: the largest displacement of a movable obstacle (m); ``movable``: the names of the
    obstacles that ``"moved"`` moves; ``target_box``: ``(lo, hi)`` corners of the box the
    ``"target"`` kind draws targets in (world frame of the base scene); ``added_radius``: the
    radius of the sphere ``"added"`` puts on the old path (m); ``clearance``: the least
    distance of the target from any obstacle (m); ``place_radius``: ``"placed"`` puts the
    humanoid uniformly in the disc of this radius (m) around its base position, at any heading.
    ``opening``: the boxes that form the opening the arm must pass (for :func:`derive_family`;
    empty when the family has none to carry over).
    """

    name: str
    description: str
    movable: Tuple[str, ...]
    move: float
    target_box: Tuple[Tuple[float, float, float], Tuple[float, float, float]]
    added_radius: float
    clearance: float
    place_radius: float = 2.0
    opening: Tuple[str, ...] = ()
    directory: Path = field(default=FAMILIES_DIR, compare=False, repr=False)

    @property
    def path(self) -> Path:
        """The base scene's file."""
        return self.directory / f"{self.name}.toml"

    def scene(self) -> Scene:
        """The base scene (loaded from :attr:`path`)."""
        if not self.path.is_file():
            raise FileError(f"{self.path}: the base scene of family {self.name!r} is missing (the families ship in the package's families/ folder)")
        return Scene.load(self.path)

    def humanoid(self) -> Humanoid:
        """The model the base scene names (loaded once per family object)."""
        cached = _HUMANOIDS.get(self.path)
        if cached is None:
            cached = _HUMANOIDS[self.path] = self.scene().load_humanoid()
        return cached

    def reference_plan(self, seed: int = 0, time_limit: float = 10.0):
        """The base scene planned from scratch by the reach alone (``mobility=False``), once per
        seed: the old path the ``"added"`` kind blocks by default."""
        from .planning import plan

        key = (self.path, seed, time_limit)
        if key not in _PLANS:
            _PLANS[key] = plan(self.humanoid(), self.scene(), seed=seed, time_limit=time_limit, mobility=False)
        return _PLANS[key]

    def variations(
        self,
        n: int,
        seed: int = 0,
        kind: str = "mixed",
        base: Optional[Scene] = None,
        plan: Any = None,
        max_attempts: int = 200,
    ) -> List["Variation"]:
        """``n`` variations of ``kind`` (:data:`KINDS`) of ``base`` (default: the family's base
        scene), from ``seed`` (the same seed, the same variations). ``plan``: for ``"added"``
        (and the added part of ``"mixed"``), a solved plan of ``base`` whose hand path gets the
        obstacle (default: :meth:`reference_plan`, when ``base`` is the family's own scene)."""
        if kind not in KINDS:
            raise InvalidArgumentError(f"kind: {kind!r} is not one of {', '.join(KINDS)}")
        if not isinstance(n, (int, np.integer)) or isinstance(n, bool) or n < 0:
            raise InvalidArgumentError(f"n: expected a count >= 0, got {n!r}")
        if not isinstance(seed, (int, np.integer)) or isinstance(seed, bool) or seed < 0:
            raise InvalidArgumentError(f"seed: expected an integer >= 0, got {seed!r}")
        if not isinstance(max_attempts, int) or max_attempts < 1:
            raise InvalidArgumentError(f"max_attempts: expected a count >= 1, got {max_attempts!r}")
        scene = self.scene() if base is None else base
        if not isinstance(scene, Scene):
            raise InvalidArgumentError(f"base: expected a multiskill.Scene, got {type(base).__name__}")
        h = self.humanoid()
        rng = np.random.default_rng(seed)
        kinds = _MIXED_KINDS
        probs = np.array([MIXED[k] for k in kinds])
        out = []
        palm_path = None
        for i in range(n):
            k = kind if kind != "mixed" else str(kinds[rng.choice(len(kinds), p=probs / probs.sum())])
            if k == "added" and palm_path is None:
                if plan is None:
                    if base is not None:
                        raise InvalidArgumentError("plan: the added kind on a base scene of your own needs a solved plan of it (plan=)")
                    plan = self.reference_plan()
                palm_path = _reach_palm_path(plan, h)
            out.append(self._draw(k, i, scene, h, rng, palm_path, max_attempts))
        return out

    # --- one variation ----------------------------------------------------------------------

    def _draw(self, kind: str, index: int, scene: Scene, h: Humanoid, rng: np.random.Generator, palm_path, max_attempts: int) -> "Variation":
        doc = _SceneDoc.of(scene)
        last = ""
        for _ in range(max_attempts):
            d = doc.copy()
            changes = getattr(self, f"_{kind}")(d, rng, palm_path)
            text = d.toml()
            try:
                v = Scene.parse(text)
            except Exception as e:  # a draw the scene format refuses: name it, never crash
                last = f"the drawn scene does not load: {e}"
                continue
            last = _solvable(h, v, self.clearance)
            if last is None:
                return Variation(self.name, kind, index, v, text, changes)
        raise InvalidArgumentError(
            f"{self.name}: no valid {kind!r} variation in {max_attempts} draws (max_attempts); the last draw failed because {last}"
        )

    def _moved(self, d: "_SceneDoc", rng: np.random.Generator, _path) -> Dict[str, Any]:
        names = {o["name"] for o in d.obstacles}
        missing = [m for m in self.movable if m not in names]
        if missing:
            raise InvalidArgumentError(f"{self.name}: movable obstacles {missing} are not in the scene")
        moved = {}
        for o in d.obstacles:
            if o["name"] in self.movable:
                off = _in_ball(rng) * self.move
                o["pose"] = o["pose"].copy()
                o["pose"][:3, 3] += off
                moved[o["name"]] = off
        return {"moved": moved}

    def _added(self, d: "_SceneDoc", rng: np.random.Generator, palm_path: np.ndarray) -> Dict[str, Any]:
        # Mid-reach: a point between 30 % and 70 % of the path's length, where the hand is away
        # from both the start (which must stay valid) and the target (which must stay clear).
        s = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(palm_path, axis=0), axis=1))]
        if s[-1] <= 0:
            raise InvalidArgumentError("plan: its hand does not move: no path to put an obstacle on")
        f = rng.uniform(0.3, 0.7)
        c = np.array([np.interp(f * s[-1], s, palm_path[:, j]) for j in range(3)])
        name = _fresh_name(d, "added")
        pose = np.eye(4)
        pose[:3, 3] = c
        d.obstacles.append({"name": name, "shape": "sphere", "pose": pose, "radius": float(self.added_radius)})
        return {"added": name, "center": c, "radius": float(self.added_radius), "path_fraction": float(f)}

    def _target(self, d: "_SceneDoc", rng: np.random.Generator, _path) -> Dict[str, Any]:
        lo, hi = (np.asarray(v, dtype=float) for v in self.target_box)
        t = rng.uniform(lo, hi)
        d.task["target"] = t
        return {"target": t}

    def _placed(self, d: "_SceneDoc", rng: np.random.Generator, _path) -> Dict[str, Any]:
        x0, y0 = d.placement["position"]
        r = self.place_radius * math.sqrt(rng.uniform())
        a = rng.uniform(-math.pi, math.pi)
        yaw = rng.uniform(-math.pi, math.pi)
        position = (x0 + r * math.cos(a), y0 + r * math.sin(a))
        move = _planar(position, d.placement["yaw"] + yaw) @ np.linalg.inv(_planar((x0, y0), d.placement["yaw"]))
        d.transform(move)
        return {"position": np.array(position), "yaw_deg": math.degrees(d.placement["yaw"]), "transform": move}


@dataclass(frozen=True, eq=False)
class Variation:
    """One drawn variation: its ``family``, ``kind``, ``index`` in the sequence, the ``scene``
    (an :class:`multiskill.Scene`), its TOML ``text`` (``Scene.parse(text)`` gives it again; save
    it to a file to plan it from the CLI) and ``changes`` (what was changed, by kind: ``moved``
    {name: offset (3,)}; ``added``, ``center``, ``radius``, ``path_fraction``; ``target``;
    ``position``, ``yaw_deg``, ``transform`` (4, 4))."""

    family: str
    kind: str
    index: int
    scene: Scene
    text: str
    changes: Dict[str, Any]

    def __repr__(self) -> str:
        return f"<Variation {self.family} #{self.index} {self.kind}>"


# --- the families -------------------------------------------------------------------------------

# Human sizes below are relative to the built-in human's arm: its reach (shoulder centre to palm,
# the arm straight) is 0.60 m; obstacles move by up to a quarter of it (0.15 m), inside the
# 10-20 cm the issue asks for. The added sphere (5 cm radius) is a little larger than the
# forearm's capsule (3.8 cm), so that the old path cannot pass it with the arm as it was. The
# target keeps 3 cm (the palm's capsule radius) from every obstacle. The hoap3 family is the
# window made for hoap3 by derive_family (its arm: 0.256 m reach, forearm 2.2 cm, palm 2 cm);
# the figures below are what derive_family gives, which a test checks.
HOAP3_WINDOW_DESCRIPTION = (
    "the window made for hoap3 (derive_family): a wall 3.4 cm thick with an 8 cm square window centred on "
    "hoap3's goal-posture forearm, the ledge and the pole scaled by its arm"
)
_FAMILIES: Dict[str, Family] = {
    f.name: f
    for f in (
        Family(
            name="window",
            description="a narrow opening: the target behind a thick wall with a 16 cm square window, a ledge under it and a pole beside",
            movable=("ledge", "pole"),
            move=0.15,
            target_box=((0.40, -0.26, 1.10), (0.48, -0.18, 1.16)),
            added_radius=0.05,
            clearance=0.03,
            opening=("wall_low", "wall_high", "wall_left", "wall_right"),
        ),
        Family(
            name="bars",
            description="a shelf behind bars: the target in a compartment behind vertical bars 12.5 cm apart, a jar beside it",
            movable=("jar",),
            move=0.15,
            target_box=((0.40, -0.26, 1.08), (0.50, -0.18, 1.18)),
            added_radius=0.05,
            clearance=0.03,
        ),
        Family(
            name="slot_box",
            description="a box with a slot: the target inside a closed box whose front has a 24 x 12 cm slot, a jar inside, a ledge under the slot and a lamp outside",
            movable=("jar", "ledge", "lamp"),
            move=0.15,
            target_box=((0.40, -0.26, 1.08), (0.50, -0.16, 1.18)),
            added_radius=0.05,
            clearance=0.03,
        ),
        Family(
            name="hoap3_window",
            description=HOAP3_WINDOW_DESCRIPTION,
            movable=("ledge", "pole"),
            move=0.06362883181441592,
            target_box=((0.16789160214849266, -0.1449353769676885, 0.3013086552399171), (0.20182697911618114, -0.111, 0.32676018796568346)),
            added_radius=0.028947368421052635,
            clearance=0.02,
            opening=("wall_low", "wall_high", "wall_left", "wall_right"),
        ),
    )
}

_MIXED_KINDS = tuple(MIXED)
_HUMANOIDS: Dict[Path, Humanoid] = {}
_PLANS: Dict[Any, Any] = {}


def families() -> List[str]:
    """The names of the shipped families."""
    return list(_FAMILIES)


def family(name: str) -> Family:
    """The family called ``name`` (one of :func:`families`)."""
    try:
        return _FAMILIES[name]
    except (KeyError, TypeError):
        raise InvalidArgumentError(f"family: {name!r} is not one of {', '.join(_FAMILIES)}") from None


# --- a family for another model --------------------------------------------------------------


@dataclass(frozen=True)
class ArmMeasures:
    """What a family's sizes are relative to, of one arm of a model at its standing start (base
    placement): ``shoulder`` (3,) world; ``reach``: shoulder centre to palm with the arm's
    joints at zero (the arm straight, m); ``forearm_radius`` and ``palm_radius``: the thickest
    collision capsules carried by the elbow and by the last arm joint."""

    shoulder: np.ndarray
    reach: float
    forearm_radius: float
    palm_radius: float


def _joint_frames(h: Humanoid, q: np.ndarray, index: int) -> Tuple[List[str], List[str]]:
    """The frames a joint moves, and of them those whose origin lies on its axis (in frame
    order: the first is the link the joint turns)."""
    F0 = h.fk(q)
    dq = q.copy()
    dq[index] += 0.3
    F = h.fk(dq)
    moved = [f for f in h.frame_names if not np.allclose(F[f], F0[f], atol=1e-12)]
    on_axis = [f for f in moved if np.allclose(F[f][:3, 3], F0[f][:3, 3], atol=1e-9)]
    return moved, on_axis


def _arm_joints(h: Humanoid, hand: str) -> Tuple[Dict[str, Any], List[int]]:
    arm = h.limb_info(f"{hand}_arm")
    qi = list(arm["q_indices"])
    # An anthropomorphic arm: three shoulder joints, the elbow, then the wrist's.
    if len(qi) < 5:
        raise InvalidArgumentError(f"model {h.name!r}: its {hand} arm has {len(qi)} joints; a derived family needs shoulder (3), elbow and wrist")
    return arm, qi


def arm_measures(h: Humanoid, hand: str = "right", q: Optional[np.ndarray] = None) -> ArmMeasures:
    """The sizes of ``h``'s ``hand`` arm (at ``q``, default the standing posture at the origin)
    that :func:`derive_family` scales a family by."""
    arm, qi = _arm_joints(h, hand)
    q = np.asarray(h.standing() if q is None else q, dtype=float)
    shoulder = _joint_frames(h, q, qi[0])[1][0]
    straight = q.copy()
    straight[qi] = 0.0
    Fs = h.fk(straight)
    reach = float(np.linalg.norm(Fs[arm["end_frame"]][:3, 3] - Fs[shoulder][:3, 3]))
    elbow_moves = set(_joint_frames(h, q, qi[3])[0])
    wrist_moves = set(_joint_frames(h, q, qi[-1])[0])
    caps = [c for c in h.collision_shapes() if c["kind"] == "capsule"]
    forearm = max((c["radius"] for c in caps if c["body_frame"] in elbow_moves - wrist_moves), default=None)
    palm = max((c["radius"] for c in caps if c["body_frame"] in wrist_moves), default=None)
    if forearm is None or palm is None:
        raise InvalidArgumentError(f"model {h.name!r}: its {hand} forearm or hand has no collision capsule to measure")
    return ArmMeasures(h.fk(q)[shoulder][:3, 3].copy(), reach, float(forearm), float(palm))


def _goal_forearm(h: Humanoid, doc: "_SceneDoc") -> Tuple[np.ndarray, np.ndarray]:
    """Elbow and wrist centres (world) of the reach's goal posture at the scene's target: the
    planner's own (the arm's IK at the target, where the goal tree starts), read from a plan of
    the task with the obstacles taken away."""
    from .planning import plan

    empty = doc.copy()
    empty.obstacles = []
    p = plan(h, Scene.parse(empty.toml()), seed=0, time_limit=10.0, mobility=False)
    if not p.solved:
        raise InvalidArgumentError(f"model {h.name!r}: the target {list(doc.task['target'])} cannot be reached even with no obstacle ({p.status})")
    q = p.trajectory(fps=100.0).Q[-1]
    _, qi = _arm_joints(h, doc.task["hand"])
    F = h.fk(q)
    elbow = F[_joint_frames(h, q, qi[3])[1][0]][:3, 3]
    wrist = F[_joint_frames(h, q, qi[-1])[1][0]][:3, 3]
    return elbow, wrist


def _crossing(h: Humanoid, doc: "_SceneDoc", x: float) -> np.ndarray:
    """Where the goal posture's forearm line crosses the plane of constant ``x`` (world)."""
    a, b = _goal_forearm(h, doc)
    if abs(b[0] - a[0]) < 1e-9:
        raise InvalidArgumentError(f"model {h.name!r}: the goal posture's forearm runs along the opening's plane")
    return a + (x - a[0]) / (b[0] - a[0]) * (b - a)


def derive_family(template: Family, model: str, name: str, description: str) -> Tuple[Family, str]:
    """``template`` (a family of the built-in human, its humanoid at the origin facing +x, with
    an ``opening`` of axis-aligned boxes in a plane of constant x) made for another ``model``:
    the new :class:`Family` and its base scene's TOML text (header comment included).

    Sizes come from the two arms (:func:`arm_measures`), none is chosen here:

    - every position is mapped about the shoulder, scaled by the ratio of the arms' reaches,
      k = reach / reach_human (the target, the obstacles, the target box); every obstacle's
      size by k too (the opening's depth, the wall's extent, the ledge, the pole);
    - then the opening, two ways: its gap made the model's forearm diameter plus the human's
      free play (gap minus forearm diameter) scaled by k, so that the play left to the arm is
      the same fraction of its length (the passage's width in joint angles, play over lever
      arm, is the human's; the model's arm may be thicker or thinner for its length); and
      moved, with everything but the target, to centre on where the model's goal posture's
      forearm crosses the opening's plane (as the human's opening is centred on the human's);
    - ``move`` and ``target_box`` scale by k; ``added_radius`` and ``clearance`` by the
      forearm's and the palm's radius (the added sphere a little thicker than the forearm,
      the target a palm's radius from every obstacle).
    """
    if not template.opening:
        raise InvalidArgumentError(f"template: family {template.name!r} names no opening to carry over")
    human = template.humanoid()
    robot = Humanoid.builtin(model)
    doc = _SceneDoc.of(template.scene())
    hand = doc.task["hand"]
    ah, ar = arm_measures(human, hand), arm_measures(robot, hand)
    k = ar.reach / ah.reach
    # Each side of the gap recedes by this from where scaling by k put it: the gap becomes
    # 2 r + k (gap_human - 2 r_human).
    widen = ar.forearm_radius - k * ah.forearm_radius

    def mapped(p: Sequence[float]) -> np.ndarray:
        return ar.shoulder + k * (np.asarray(p, dtype=float) - ah.shoulder)

    opening = [o for o in doc.obstacles if o["name"] in template.opening]
    if len(opening) != len(template.opening) or any(o["shape"] != "box" or not np.allclose(o["pose"][:3, :3], np.eye(3)) for o in opening):
        raise InvalidArgumentError(f"template: the opening of {template.name!r} must be axis-aligned boxes {template.opening}")
    x_plane = float(np.mean([o["pose"][0, 3] for o in opening]))
    centre_h = _crossing(human, doc, x_plane)
    # The opening must close the gap along y and z: boxes on either side of the centre.
    for a in (1, 2):
        lo = [o["pose"][a, 3] + o["size"][a] / 2 for o in opening if o["pose"][a, 3] + o["size"][a] / 2 < centre_h[a]]
        hi = [o["pose"][a, 3] - o["size"][a] / 2 for o in opening if o["pose"][a, 3] - o["size"][a] / 2 > centre_h[a]]
        if not lo or not hi:
            raise InvalidArgumentError(f"template: the opening of {template.name!r} is not closed on both sides along axis {'xyz'[a]}")
    out = doc.copy()
    out.name = f"{name} family"
    out.placement["model"] = {"builtin": model}
    out.task["target"] = mapped(doc.task["target"])
    out.obstacles = []
    for was in doc.obstacles:
        o = dict(was)
        o["pose"] = was["pose"].copy()
        o["pose"][:3, 3] = mapped(was["pose"][:3, 3])
        for key in ("radius", "length"):
            if key in o:
                o[key] = float(o[key]) * k
        if "size" in o:
            o["size"] = np.asarray(o["size"], dtype=float) * k
        if o["name"] in template.opening:
            size, c = o["size"].copy(), o["pose"][:3, 3]
            for a in (1, 2):
                lo, hi = was["pose"][a, 3] - was["size"][a] / 2, was["pose"][a, 3] + was["size"][a] / 2
                if hi < centre_h[a]:  # below / beside the gap: its near face recedes
                    size[a] -= widen
                    c[a] -= widen / 2
                elif lo > centre_h[a]:
                    size[a] -= widen
                    c[a] += widen / 2
                else:  # spans the gap along this axis: it grows with it
                    size[a] += 2 * widen
            if np.any(size <= 0):
                raise InvalidArgumentError(f"template: widening the opening of {template.name!r} for {model!r} leaves {o['name']!r} no size")
            o["size"] = size
        out.obstacles.append(o)
    centre_r = _crossing(robot, out, float(mapped([x_plane, 0.0, 0.0])[0]))
    shift = centre_r - mapped(centre_h)
    shift[0] = 0.0
    for o in out.obstacles:
        o["pose"][:3, 3] += shift
    lo, hi = (mapped(c) for c in template.target_box)
    fam = Family(
        name=name,
        description=description,
        movable=template.movable,
        move=template.move * k,
        target_box=(tuple(float(v) for v in lo), tuple(float(v) for v in hi)),
        added_radius=template.added_radius * ar.forearm_radius / ah.forearm_radius,
        clearance=template.clearance * ar.palm_radius / ah.palm_radius,
        place_radius=template.place_radius,
        opening=template.opening,
    )
    header = (
        f"# Family {name!r} (docs/scenarios.md): family {template.name!r} made for {model!r} by\n"
        f"# multiskill.scenarios.derive_family: positions about the shoulder and sizes scaled by the\n"
        f"# arms' reach ratio ({k:.4f}); the opening's gap the forearm's diameter plus the human's free\n"
        f"# play scaled by that ratio ({widen * 100:+.2f} cm a side), centred on {model}'s goal-posture\n"
        f"# forearm. Generated: tests/test_scenarios_families.py\n"
        f"# checks that this file is what derive_family gives. Format: docs/scene-format.md.\n\n"
    )
    return fam, header + out.toml()


# --- checks ---------------------------------------------------------------------------------------


def _solvable(h: Humanoid, scene: Scene, clearance: float) -> Optional[str]:
    """None when the scene's task passes the cheap solvability checks, else why not."""
    q0 = scene.start(h)
    r = scene.check(h, q0)
    if not r.valid:
        return f"the start is invalid: {r.reason}"
    task = scene.task
    if task is None:
        return "the scene has no task"
    for o in scene.obstacle_dicts:
        dist = point_obstacle_distance(task.target, o)
        if dist < clearance:
            return f"the target is {dist:.3f} m from obstacle {o['name']!r} (clearance {clearance} m)"
    # The planner itself says whether the reach's goal posture is valid: a short search of the
    # reach alone (one RRT extension per expansion) without one is exhausted after its state's
    # few requeues and the `refills` rounds (9 expansions with the default 8 refills); with
    # one it goes on to the expansion limit (or is solved). 64 expansions leave room for both.
    from .planning import plan

    probe = plan(h, scene, seed=0, time_limit=1.0, mobility=False, max_expansions=64, k1=1)
    if probe.status in ("solved", "expansion_limit"):
        return None
    if probe.status == "exhausted":
        return "the reach's goal posture at the target is invalid (collides or breaks a limit)"
    return f"the reach alone cannot start ({probe.status})"


def point_obstacle_distance(p, o: Mapping[str, Any]) -> float:
    """Distance from point ``p`` (world) to obstacle ``o`` (a ``Scene.obstacle_dicts`` item),
    0 inside. A mesh counts as its points' bounding box in its own frame (an upper bound on
    its hull, so the clearance it gives is on the safe side)."""
    T = np.asarray(o["pose"], dtype=float)
    x = T[:3, :3].T @ (np.asarray(p, dtype=float) - T[:3, 3])
    shape = o["shape"]
    if shape == "box":
        return float(np.linalg.norm(np.maximum(np.abs(x) - np.asarray(o["size"]) / 2, 0.0)))
    if shape == "sphere":
        return max(float(np.linalg.norm(x)) - o["radius"], 0.0)
    if shape == "capsule":
        z = float(np.clip(x[2], -o["length"] / 2, o["length"] / 2))
        return max(float(np.linalg.norm(x - [0.0, 0.0, z])) - o["radius"], 0.0)
    if shape == "cylinder":
        radial = max(float(np.hypot(x[0], x[1])) - o["radius"], 0.0)
        axial = max(abs(float(x[2])) - o["length"] / 2, 0.0)
        return float(np.hypot(radial, axial))
    v = np.asarray(o["vertices"], dtype=float)
    lo, hi = v.min(axis=0), v.max(axis=0)
    return float(np.linalg.norm(np.maximum(np.maximum(lo - x, x - hi), 0.0)))


def _reach_palm_path(plan: Any, h: Humanoid) -> np.ndarray:
    """The palm's positions (n, 3) during a solved plan's reach motions."""
    if not getattr(plan, "solved", False):
        status = getattr(plan, "status", type(plan).__name__)
        raise InvalidArgumentError(f"plan: the added kind needs a solved plan (its hand path), got {status!r}")
    reach = [s for s in plan.skills if s["skill"].startswith("reach_")]
    hand = reach[-1]["skill"].removeprefix("reach_") + "_hand"
    traj = plan.trajectory(fps=100.0)
    t0, t1 = reach[0]["start_time"], reach[-1]["start_time"] + reach[-1]["duration"]
    keep = (traj.times >= t0 - 1e-9) & (traj.times <= t1 + 1e-9)
    poses = h.fk_batch(traj.Q[keep], frames=[hand])
    return poses[:, 0, :3, 3]


# --- scenes as data, and back to TOML --------------------------------------------------------------


@dataclass
class _SceneDoc:
    """A scene's contents as plain data (what a variation edits), written back as TOML."""

    name: Optional[str]
    floor: bool
    placement: Dict[str, Any]
    obstacles: List[Dict[str, Any]]
    task: Dict[str, Any]

    @classmethod
    def of(cls, scene: Scene) -> "_SceneDoc":
        p = scene.placement
        if p is None or scene.task_dict is None:
            raise InvalidArgumentError("base: a family's scene needs a [humanoid] and a [task]")
        obstacles = [{k: (np.array(v) if isinstance(v, np.ndarray) else v) for k, v in d.items()} for d in scene.obstacle_dicts]
        return cls(scene.name, scene.floor, dict(p), obstacles, dict(scene.task_dict))

    def copy(self) -> "_SceneDoc":
        return _SceneDoc(self.name, self.floor, dict(self.placement), [dict(o) for o in self.obstacles], dict(self.task))

    def transform(self, M: np.ndarray) -> None:
        """Moves everything (humanoid, obstacles, target) by the planar rigid motion ``M``."""
        x, y = self.placement["position"]
        p = M @ np.array([x, y, 0.0, 1.0])
        self.placement["position"] = (float(p[0]), float(p[1]))
        self.placement["yaw"] = _wrap(self.placement["yaw"] + math.atan2(M[1, 0], M[0, 0]))
        for o in self.obstacles:
            o["pose"] = M @ o["pose"]
        self.task["target"] = (M @ np.r_[self.task["target"], 1.0])[:3]
        if self.task.get("orientation") is not None:
            self.task["orientation"] = M[:3, :3] @ self.task["orientation"]

    def toml(self) -> str:
        out = []
        if self.name:
            out.append(f"name = {_str(self.name)}\n")
        if not self.floor:
            out.append("[floor]\nenabled = false\n")
        m = self.placement["model"]
        if "builtin" in m:
            model = _str(m["builtin"])
        elif "name" in m:
            model = _str(m["name"])
        else:
            model = f"{{ urdf = {_str(str(m['urdf']))}, limbs = {_str(str(m['limbs']))} }}"
        x, y = self.placement["position"]
        out.append(f"[humanoid]\nmodel = {model}\nposition = {_nums([x, y])}\nyaw_deg = {_num(math.degrees(self.placement['yaw']))}\n")
        for o in self.obstacles:
            T = o["pose"]
            lines = [f"[[obstacle]]", f"name = {_str(o['name'])}", f"shape = {_str(o['shape'])}"]
            if o["shape"] == "box":
                lines.append(f"size = {_nums(o['size'])}")
            elif o["shape"] == "sphere":
                lines.append(f"radius = {_num(o['radius'])}")
            elif o["shape"] in ("capsule", "cylinder"):
                lines += [f"radius = {_num(o['radius'])}", f"length = {_num(o['length'])}"]
            else:  # a mesh: its (scaled) hull points, inline
                lines.append("vertices = [" + ", ".join(_nums(v) for v in np.asarray(o["vertices"])) + "]")
            lines.append(f"position = {_nums(T[:3, 3])}")
            rpy = _rpy_deg(T[:3, :3])
            if np.any(np.abs(rpy) > 0):
                lines.append(f"rpy_deg = {_nums(rpy)}")
            out.append("\n".join(lines) + "\n")
        t = self.task
        lines = ["[task]", f"hand = {_str(t['hand'])}", f"target = {_nums(t['target'])}", f"tolerance = {_num(t['tolerance'])}"]
        if t.get("orientation") is not None:
            lines.append(f"orientation_rpy_deg = {_nums(_rpy_deg(np.asarray(t['orientation'])))}")
        out.append("\n".join(lines) + "\n")
        return "\n".join(out)


def scene_toml(scene: Scene) -> str:
    """A scene written back as TOML text (docs/scene-format.md): ``Scene.parse`` of it gives the
    same scene (meshes as their points, inline). The scene needs a humanoid and a task."""
    return _SceneDoc.of(scene).toml()


def _num(v: float) -> str:
    return repr(float(v))  # shortest text that reads back as the same float


def _nums(v) -> str:
    return "[" + ", ".join(_num(x) for x in np.asarray(v, dtype=float).ravel()) + "]"


def _str(s: str) -> str:
    return '"' + s.replace("\\", "\\\\").replace('"', '\\"') + '"'


def _rpy_deg(R: np.ndarray) -> np.ndarray:
    """Roll, pitch, yaw (degrees) of R = Rz(yaw)·Ry(pitch)·Rx(roll), the scene format's convention."""
    pitch = math.asin(-max(-1.0, min(1.0, R[2, 0])))
    if abs(R[2, 0]) < 1 - 1e-12:
        roll, yaw = math.atan2(R[2, 1], R[2, 2]), math.atan2(R[1, 0], R[0, 0])
    else:  # gimbal lock: the yaw takes the whole turn about z
        roll, yaw = 0.0, math.atan2(-R[0, 1], R[1, 1])
    out = np.degrees([roll, pitch, yaw])
    out[np.abs(out) < 1e-12] = 0.0
    return out


def _planar(position: Sequence[float], yaw: float) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    M = np.eye(4)
    M[:2, :2] = [[c, -s], [s, c]]
    M[0, 3], M[1, 3] = position
    return M


def _wrap(a: float) -> float:
    return (a + math.pi) % (2 * math.pi) - math.pi


def _in_ball(rng: np.random.Generator) -> np.ndarray:
    """A point uniform in the unit ball."""
    while True:
        v = rng.uniform(-1.0, 1.0, 3)
        if v @ v <= 1.0:
            return v


def _fresh_name(d: _SceneDoc, stem: str) -> str:
    names = {o["name"] for o in d.obstacles}
    i = 0
    while f"{stem}_{i}" in names:
        i += 1
    return f"{stem}_{i}"
