"""Skills (paper §2): controllers that turn a parameter into a whole-body motion on [0, 1].

    >>> import multiskill as ms
    >>> h, scene = ms.Humanoid.builtin("human"), ms.Scene.empty()
    >>> q = h.standing()
    >>> hand = h.fk(q)["right_hand"][:3, 3]
    >>> m = ms.skills.Reach(hand="right").instantiate(h, scene, q, hand + [0.25, 0.0, 0.3])
    >>> m.valid, m.start_mode, bool((m.eval(0.0) == q).all())
    (True, 'ssff', True)

- :func:`Reach` (manipulation, explorative): the palm to a world position (3,) or pose
  (4, 4) on a straight line, minimum-jerk timing, IK at every sample; with the weight on
  both feet (mode ``ss..``).
- :func:`Step` (mobility): the free foot to ``[dx, dy, dyaw]`` in the support sole's frame
  (forward, sideways away from the support foot, turn); needs a free foot (mode ``fsff`` or
  ``sfff``), which :func:`Balance` provides, and the trunk upright (``max_lean``).
- :func:`Balance` (mobility): the root by ``[dz, dx, dy, yaw, pitch, roll]`` (heading frame;
  pitch > 0 bends forward), the feet held by leg IK; support follows the centre of mass.

``skill.instantiate(h, scene, q, param)`` returns a :class:`Motion`: ``eval(s)``,
``sample(n)``, ``valid`` / ``reason`` (validated at 1 cm / 1° resolution), ``duration``,
``length``, ``start_mode`` / ``end_mode``. A skill that refuses (not applicable, parameter
out of range, no IK) still returns a Motion, with ``produced = False`` and the reason.
"""

from __future__ import annotations

from ._native import Motion, Skill

__all__ = ["Skill", "Motion", "Reach", "Step", "Balance"]


class Reach(Skill):
    """The reaching skill for the ``"left"`` or ``"right"`` arm. Settings (keywords; the
    defaults in ``Reach().settings``): ``hand_speed`` (mean palm speed, arm lengths per s),
    ``min_duration`` (s), ``range_margin`` (arm lengths beyond full extension that count as in
    range), ``rotation_weight`` (arm lengths per rad of hand rotation in the motion length)."""

    def __new__(cls, hand: str = "right", **settings: float):
        return super().__new__(cls, "reach", hand, settings)


class Step(Skill):
    """The stepping skill for the ``"left"`` or ``"right"`` foot, or ``"either"`` (the free
    one). Settings (keywords; defaults in ``Step().settings``): the step region ``forward``,
    ``backward``, ``max_width`` (leg lengths), ``gap`` (sole widths), ``max_turn`` (rad),
    ``lift`` (leg lengths), ``foot_speed`` (leg lengths per s), ``min_duration`` (s),
    ``max_lean`` (rad: the most the trunk may lean from upright for a step to start; the step
    holds it). The foot rises before it moves, heel first where the leg needs it."""

    def __new__(cls, foot: str = "either", **settings: float):
        return super().__new__(cls, "step", foot, settings)


class Balance(Skill):
    """The balance skill. Settings (keywords; defaults in ``Balance().settings``): the root's
    region ``down``, ``up``, ``shift`` (leg lengths), ``max_yaw``, ``max_pitch``,
    ``min_pitch``, ``max_roll`` (rad), ``root_speed`` (leg lengths per s), ``turn_speed``
    (rad/s), ``min_duration`` (s), ``rotation_weight``, ``com_margin`` (sole widths),
    ``max_repeat`` (most balance motions in a row in a plan, 0 = no bound)."""

    def __new__(cls, **settings: float):
        return super().__new__(cls, "balance", None, settings)
