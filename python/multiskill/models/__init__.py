"""The model files that ship with multiskill (package data).

- ``human.urdf`` / ``human.limbs.toml``, ``hoap3.urdf`` / ``hoap3.limbs.toml``: the built-in
  models (the Rust core compiles the same files in; ``Humanoid.builtin(name)``).
- ``romeo.limbs.toml``, ``jvrc1.limbs.toml``, ``gr2t2.limbs.toml``: limb maps for real robots
  whose URDFs install from PyPI (``Humanoid.robot(name)``); ``ROBOTS.md`` documents them.
"""

from __future__ import annotations

from pathlib import Path
from typing import List

__all__ = ["MODELS_DIR", "builtin_names", "builtin_urdf_path", "builtin_limbs_path", "limb_map_path", "limb_map_names"]

#: This folder.
MODELS_DIR = Path(__file__).resolve().parent

_BUILTIN = ("human", "hoap3")


def builtin_names() -> List[str]:
    """The built-in models' names."""
    return list(_BUILTIN)


def _builtin_file(name: str, suffix: str) -> Path:
    if name not in _BUILTIN:
        from ..errors import InvalidArgumentError

        raise InvalidArgumentError(f"name: unknown built-in model {name!r} (built-in models: {', '.join(_BUILTIN)})")
    return MODELS_DIR / (name + suffix)


def builtin_urdf_path(name: str) -> Path:
    """The URDF file of built-in model ``name`` (``"human"`` or ``"hoap3"``)."""
    return _builtin_file(name, ".urdf")


def builtin_limbs_path(name: str) -> Path:
    """The limb-map file of built-in model ``name``."""
    return _builtin_file(name, ".limbs.toml")


def limb_map_names() -> List[str]:
    """Names of every shipped limb map (built-in models and robots)."""
    return sorted(p.name[: -len(".limbs.toml")] for p in MODELS_DIR.glob("*.limbs.toml"))


def limb_map_path(name: str) -> Path:
    """The shipped limb map ``name`` (``"romeo"``, ``"human"``...)."""
    from .._robots import limb_map_path as _lmp

    return _lmp(name)
