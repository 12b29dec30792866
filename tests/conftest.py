"""Shared fixtures: models (loaded once) and scene files written for the tests."""

from __future__ import annotations

import importlib.metadata
import textwrap
from pathlib import Path

import numpy as np
import pytest

import multiskill as ms

REPO = Path(__file__).resolve().parent.parent

#: A scene with the human standing at (0.2, -0.1) turned 30 degrees, a table in front (clear
#: of the body) and a right-hand task above it.
REACH_SCENE = """\
name = "reach over a table"

[humanoid]
model = "human"
position = [0.2, -0.1]
yaw_deg = 30.0

[[obstacle]]
name = "table"
shape = "box"
position = [1.2, 0.4, 0.35]
rpy_deg = [0.0, 0.0, 30.0]
size = [0.6, 1.0, 0.7]

[[obstacle]]
name = "lamp"
shape = "sphere"
position = [-1.5, 1.5, 1.2]
radius = 0.15

[task]
hand = "right"
target = [1.0, 0.2, 0.9]
tolerance = 0.01
"""

#: The same humanoid with a pillar through its chest.
BLOCKED_SCENE = """\
name = "pillar through the chest"

[humanoid]
model = "human"
position = [0.0, 0.0]

[[obstacle]]
name = "pillar"
shape = "cylinder"
position = [0.0, 0.0, 1.3]
radius = 0.05
length = 0.4
"""


def write(tmp: Path, name: str, text: str) -> Path:
    p = tmp / name
    p.write_text(textwrap.dedent(text))
    return p


@pytest.fixture(scope="session")
def human() -> ms.Humanoid:
    return ms.Humanoid.builtin("human")


@pytest.fixture(scope="session")
def hoap3() -> ms.Humanoid:
    return ms.Humanoid.builtin("hoap3")


@pytest.fixture(scope="session", params=["human", "hoap3"])
def builtin_model(request) -> ms.Humanoid:
    return ms.Humanoid.builtin(request.param)


@pytest.fixture(scope="session")
def scene_dir(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("scenes")


@pytest.fixture(scope="session")
def reach_scene_path(scene_dir) -> Path:
    return write(scene_dir, "reach.toml", REACH_SCENE)


@pytest.fixture(scope="session")
def blocked_scene_path(scene_dir) -> Path:
    return write(scene_dir, "blocked.toml", BLOCKED_SCENE)


@pytest.fixture(scope="session")
def reach_scene(reach_scene_path) -> ms.Scene:
    return ms.Scene.load(reach_scene_path)


def package_installed(dist: str) -> bool:
    try:
        importlib.metadata.distribution(dist)
    except importlib.metadata.PackageNotFoundError:
        return False
    return True


def random_configs(h: ms.Humanoid, n: int, seed: int = 0, spread: float = 1.0) -> np.ndarray:
    """Random configurations: unit root quaternions, joints uniform inside (a fraction
    ``spread`` of) their limits, around the standing configuration."""
    rng = np.random.default_rng(seed)
    lo, hi = h.joint_limits()
    base = h.standing()
    Q = np.tile(base, (n, 1))
    Q[:, :3] += rng.uniform(-0.5, 0.5, (n, 3))
    quat = rng.normal(size=(n, 4))
    Q[:, 3:7] = quat / np.linalg.norm(quat, axis=1, keepdims=True)
    jl, jh = lo[7:], hi[7:]
    mid = 0.5 * (jl + jh)
    Q[:, 7:] = rng.uniform(mid - spread * (mid - jl), mid + spread * (jh - mid), (n, len(jl)))
    return Q
