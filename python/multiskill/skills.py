"""Skills (paper §2): controllers that turn a parameter into a whole-body motion on [0, 1].

    >>> import multiskill as ms
    >>> h, scene = ms.Humanoid.builtin("human"), ms.Scene.empty()
    >>> q = h.standing()
    >>> hand = h.fk(q)["right_hand"][:3, 3]
    >>> m = ms.skills.Reach(hand="right").instantiate(h, scene, q, hand + [0.25, 0.0, 0.3])
    >>> m.valid, m.start_mode, bool((m.eval(0.0) == q).all())
    (True, 'ssff', True)

- :func:`Reach` (manipulation, explorative): the palm to a world position (3,) or pose
  (4, 4) on a straight line, minimum-jerk timing, IK at every sample.
- :func:`Step` (mobility): the free foot to ``[dx, dy, dyaw]`` in the support sole's frame
  (forward, sideways away from the support foot, turn); needs a free foot (mode ``fsff`` or
  ``sfff``), which :func:`Balance` provides.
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


def Reach(hand: str = "right") -> Skill:
    """The reaching skill for the ``"left"`` or ``"right"`` arm."""
    return Skill.reach(hand)


def Step(foot: str = "either") -> Skill:
    """The stepping skill for the ``"left"`` or ``"right"`` foot, or ``"either"`` (the free one)."""
    return Skill.step(foot)


def Balance() -> Skill:
    """The balance skill."""
    return Skill.balance()
