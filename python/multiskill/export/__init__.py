"""Exports of a :class:`~multiskill.Trajectory` for other tools.

- :mod:`~multiskill.export.csv`: joint trajectories for controllers and spreadsheets
  (``time``, the root pose, one column per joint; reads back exactly).
- :mod:`~multiskill.export.bvh`: a BVH skeleton and animation for animation tools (Blender).
- :mod:`~multiskill.export.gltf`: a binary glTF 2.0 (.glb) file with the animated body.

Each is also a :class:`~multiskill.Trajectory` method: ``to_csv``, ``to_bvh``, ``to_gltf``.
"""

from __future__ import annotations

from .bvh import bvh_skeleton, write_bvh
from .csv import read_csv, write_csv
from .gltf import write_gltf

__all__ = ["write_csv", "read_csv", "write_bvh", "bvh_skeleton", "write_gltf"]
