"""Attractor-guided planning from a task memory (paper §4.1–4.2; DESIGN §8).

A query finds the remembered tasks most like the current one, in three steps:

1. the memory file's pre-filter (:meth:`multiskill.Memory.candidates`): the same model (its
   kinematics' hash) and hand, the target within :data:`PREFILTER` × the local-obstacle
   radius of the current target, in the body frame;
2. the paper's similarity, computed by the core (``learning::similarity``): the hands'
   start landmarks, the targets, and the obstacles near the hand's start and near the target,
   compared both ways (an obstacle added on the old path counts);
3. the best ``k`` re-scored by how many of their attractor segments the current scene blocks
   (the remembered reach replayed through its attractors, here), as Lightning's repair
   picks among its nearest: fewest blocked first, then the nearest.

``ms.plan(h, scene, memory=mem)`` plans with the best match's attractors guiding the reach
search (``learning::AttractorSampler``: a budget of guided draws per tree, then uniform, so a
misleading memory costs little); ``learn=True`` adds the solved task to the memory.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from typing import Any, Dict, List, Optional

import numpy as np

from . import _native

#: How many of the nearest candidates are re-scored by their blocked segments.
DEFAULT_K = 5
#: A remembered task guides a plan only within this distance, × the local-obstacle radius
#: (0.5 × the arm's length): an obstacle with no counterpart near the hand or the target
#: counts one radius (the similarity caps each nearest distance there), so 4 is about four
#: obstacles in the hand's neighbourhoods wholly unlike the remembered ones. Beyond it the
#: tasks share a model and a target, not a problem, and the plan is made from scratch
#: (measured on the learning families: obstacles moved 15 cm score 0.5-3.3 radii, another family's
#: tasks 16-17).
SIMILAR_WITHIN = 4.0
#: The pre-filter's radius about the target, × the local-obstacle radius: a sixth of the
#: arm's length (10 cm for a human, a hand's length). A remembered target farther off puts
#: the remembered path's end that far from the goal; the goal tree then starts off its
#: attractors, and the pre-filter's cost grows with the cube of the radius.
PREFILTER = 1.0 / 3.0
#: Most candidates scored per query: the nearest by target beyond it are left out (the
#: pre-filter's cell can hold many tasks of one family).
MAX_CANDIDATES = 200


@dataclass(frozen=True)
class Match:
    """A remembered task found by :func:`query`: its ``id`` in the memory, the similarity
    ``distance`` (m) and its terms (``start``, ``goal``, ``obstacles``), the attractor segments
    the current scene ``blocked`` of ``segments`` (None when not re-scored), its ``record``
    (read from the memory when first asked for) and ``record_json``; ``radius``: the query's
    local-obstacle radius (m)."""

    id: int
    hand: str
    radius: float
    distance: float
    start: float
    goal: float
    obstacles: float
    blocked: Optional[int]
    segments: Optional[int]
    _candidate: Any = field(repr=False, compare=False)

    @property
    def record(self) -> Dict[str, Any]:
        return self._candidate.record

    @property
    def record_json(self) -> str:
        return self._candidate.record_json

    def why(self) -> str:
        """The match in a sentence: its terms and blocked segments."""
        b = "" if self.blocked is None else f", {self.blocked} of {self.segments} attractor segments blocked here"
        return (
            f"task {self.id} ({self.record.get('scene') or 'no scene'}, {self.hand} hand): distance {self.distance:.3f} m "
            f"(start {self.start:.3f}, goal {self.goal:.3f}, obstacles {self.obstacles:.3f}){b}"
        )

    def as_dict(self) -> Dict[str, Any]:
        return {
            "id": self.id,
            "hand": self.hand,
            "distance": self.distance,
            "terms": {"start": self.start, "goal": self.goal, "obstacles": self.obstacles},
            "blocked": self.blocked,
            "segments": self.segments,
            "scene": self.record.get("scene"),
            "seed": self.record.get("seed"),
        }


#: The retrieval rules :func:`query` knows: the paper's (postures, targets and local
#: obstacles, then the blocked segments) and, for comparison, start/goal alone (OMPL
#: Lightning's rule: no obstacle term, no re-scoring).
RETRIEVALS = ("similarity", "start_goal")


def query(
    memory, h, scene, task: Any = None, k: int = DEFAULT_K, q=None, skills=None, mode: Optional[str] = None, retrieval: str = "similarity"
) -> List[Match]:
    """The remembered tasks most like ``task`` in ``scene`` (from ``q``), best first: up to
    ``k`` of the nearest by similarity re-scored by their blocked attractor segments (fewest
    first; in order of distance, stopping at the first with none blocked), then the other
    candidates by distance alone (``blocked`` None). Empty when nothing passes the pre-filter.
    ``retrieval="start_goal"``: by the start and goal terms alone, not re-scored."""
    from .errors import InvalidArgumentError
    from .planning import _task_args

    if not (isinstance(k, int) and not isinstance(k, bool) and k >= 0):
        raise InvalidArgumentError(f"k: expected an integer >= 0, got {k!r}")
    if retrieval not in RETRIEVALS:
        raise InvalidArgumentError(f"retrieval: {retrieval!r} is not one of {', '.join(RETRIEVALS)}")
    obstacles = retrieval == "similarity"
    queries = _native._task_queries(h, scene, q=q, mode=mode, skills=None if skills is None else list(skills), **_task_args(task))
    scored = []
    for tq in queries:
        cands = memory.candidates(tq.model_hash, tq.hand, tq.target, PREFILTER * tq.radius)
        if len(cands) > MAX_CANDIDATES:
            here = np.asarray(tq.target)
            order = np.argsort([float(np.linalg.norm(c.target - here)) for c in cands], kind="stable")
            cands = [cands[i] for i in order[:MAX_CANDIDATES]]
        # The scoring arrays of those kept, read together (None of the others').
        cands = memory.read_scoring(cands)
        if not cands:
            continue
        keys = [
            {
                "start_param": c.start_param,
                "target": c.target,
                "orientation": None if np.isnan(c.orientation).any() else c.orientation,
                "obstacles_start": c.obstacles_start,
                "obstacles_goal": c.obstacles_goal,
                "radius": c.radius,
            }
            for c in cands
        ]
        for c, d in zip(cands, tq.distances(keys, h2=1.0 if obstacles else 0.0)):
            scored.append((d, c, tq))
    scored.sort(key=lambda s: (s[0][0], s[1].id))
    # Re-scoring in order of distance: the first with no blocked segment is the best there
    # is (fewest blocked, then nearest), so the rest are not replayed.
    out: List[Match] = []
    rescored = 0
    for d, c, tq in scored:
        blocked = segments = None
        if obstacles and rescored < k and not any(m.blocked == 0 for m in out):
            b = tq.blocked(c.record_json)
            rescored += 1
            if b is not None:
                blocked, segments = b
        out.append(Match(c.id, tq.hand, tq.radius, d[0], d[1], d[2], d[3], blocked, segments, c))
    head = sorted(out[:rescored] if obstacles else [], key=lambda m: (m.blocked if m.blocked is not None else 1 << 30, m.distance, m.id))
    return head + out[len(head):]


def guide_of(matches: List[Match], max_distance: Optional[float] = None) -> Optional[Match]:
    """The match to plan with: the first (best) one within ``max_distance`` (m; None:
    :data:`SIMILAR_WITHIN` × its radius), or None: nothing similar, plan from scratch."""
    for m in matches:
        if m.distance <= (SIMILAR_WITHIN * m.radius if max_distance is None else max_distance):
            return m
    return None
