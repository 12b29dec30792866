"""The exceptions multiskill raises.

Every error the library raises on bad input is a :class:`MultiskillError`; each subclass is
also the built-in exception a Python user would expect, so ``except OSError`` or
``except ValueError`` work too::

    MultiskillError
    ├── FileError(OSError)           a file cannot be read          .path
    ├── ParseError(ValueError)       a field is missing or wrong    .path, .field
    ├── ModelError(ValueError)       a URDF and its limb map disagree .model
    ├── InvalidArgumentError(ValueError)  a bad argument (shape, name, value)
    ├── MissingPackageError(ImportError)  a robot's pip package is not installed .package
    ├── InternalError(RuntimeError)  a bug in the core (a Rust panic caught at the boundary)
    ├── TaskRecordError(InvalidArgumentError)  a task record's field is bad  .field
    └── TaskMemoryError              a task memory file cannot be used  .path
        ├── MemoryFileError(OSError)      a directory, a read-only place, cannot be opened
        ├── NotAMemoryError(ValueError)   not SQLite, or SQLite but not a task memory
        ├── CorruptMemoryError(ValueError) SQLite reports the file damaged
        ├── MemoryVersionError(ValueError) another schema version  .found, .expected
        └── UnknownTaskError(KeyError)    no task with that id  .task_id

(``TaskMemoryError`` is not named ``MemoryError``, which is Python's out-of-memory error.)

An *invalid configuration* or an *infeasible task* is not an error: it is a value
(``Scene.check`` returns why a configuration is invalid).

The Rust extension raises these same classes (it imports them from this module).
"""

from __future__ import annotations

from typing import Optional

__all__ = [
    "MultiskillError",
    "FileError",
    "ParseError",
    "ModelError",
    "InvalidArgumentError",
    "MissingPackageError",
    "InternalError",
    "TaskRecordError",
    "TaskMemoryError",
    "MemoryFileError",
    "NotAMemoryError",
    "CorruptMemoryError",
    "MemoryVersionError",
    "UnknownTaskError",
]


class MultiskillError(Exception):
    """Base class of every multiskill error."""


class FileError(MultiskillError, OSError):
    """A file could not be read at all (missing, unreadable). ``.path`` names it."""

    path: Optional[str] = None

    def __init__(self, message: str, path: Optional[str] = None) -> None:
        super().__init__(message)
        self.path = path
        self.filename = path

    def __str__(self) -> str:  # OSError's own __str__ formats errno/strerror, which we lack
        return str(self.args[0]) if self.args else ""

    def __reduce__(self):  # keep the attributes across pickling (process pools)
        return (type(self), (str(self), self.path))


class ParseError(MultiskillError, ValueError):
    """A file was read but a field is missing, mistyped or out of range.

    ``.path`` is the file, ``.field`` a dotted path such as ``obstacle[2].size``.
    """

    path: Optional[str] = None
    field: Optional[str] = None

    def __init__(self, message: str, path: Optional[str] = None, field: Optional[str] = None) -> None:
        super().__init__(message)
        self.path = path
        self.field = field

    def __reduce__(self):
        return (type(self), (str(self), self.path, self.field))


class ModelError(MultiskillError, ValueError):
    """The model is inconsistent (a URDF and its limb map disagree...). ``.model`` names it."""

    model: Optional[str] = None

    def __init__(self, message: str, model: Optional[str] = None) -> None:
        super().__init__(message)
        self.model = model

    def __reduce__(self):
        return (type(self), (str(self), self.model))


class InvalidArgumentError(MultiskillError, ValueError):
    """A call received an argument of the wrong shape, type or value; the message names it."""


class MissingPackageError(MultiskillError, ImportError):
    """A robot model lives in a pip package that is not installed. ``.package`` names it."""

    package: Optional[str] = None

    def __init__(self, message: str, package: Optional[str] = None) -> None:
        super().__init__(message)
        self.package = package

    def __reduce__(self):
        return (type(self), (str(self), self.package))


class InternalError(MultiskillError, RuntimeError):
    """A bug in the multiskill core, caught at the Python boundary. Please report it."""


class TaskRecordError(InvalidArgumentError):
    """A task record (``multiskill.memory.validate_record``) has a missing, mistyped or
    out-of-range field. ``.field`` is a dotted path such as ``stats.rrt_nodes`` or
    ``obstacles_goal[2][5]``."""

    field: Optional[str] = None

    def __init__(self, message: str, field: Optional[str] = None) -> None:
        super().__init__(message)
        self.field = field

    def __reduce__(self):
        return (type(self), (str(self), self.field))


class TaskMemoryError(MultiskillError):
    """A task memory file (``multiskill.Memory``) cannot be used. ``.path`` names it."""

    path: Optional[str] = None

    def __init__(self, message: str, path: Optional[str] = None) -> None:
        super().__init__(message)
        self.path = path

    def __str__(self) -> str:  # OSError's and KeyError's own __str__ would reformat it
        return str(self.args[0]) if self.args else ""

    def __reduce__(self):
        return (type(self), (str(self), self.path))


class MemoryFileError(TaskMemoryError, OSError):
    """The memory's path is a directory, in a read-only place, or cannot be opened."""

    def __init__(self, message: str, path: Optional[str] = None) -> None:
        super().__init__(message, path)
        self.filename = path


class NotAMemoryError(TaskMemoryError, ValueError):
    """The file is not SQLite, or is an SQLite database that is not a task memory."""


class CorruptMemoryError(TaskMemoryError, ValueError):
    """SQLite reports the memory file damaged (truncated, overwritten)."""


class MemoryVersionError(TaskMemoryError, ValueError):
    """The memory file has another schema version than this multiskill reads."""

    found: Optional[int] = None
    expected: Optional[int] = None

    def __init__(self, message: str, path: Optional[str] = None, found: Optional[int] = None, expected: Optional[int] = None) -> None:
        super().__init__(message, path)
        self.found = found
        self.expected = expected

    def __reduce__(self):
        return (type(self), (str(self), self.path, self.found, self.expected))


class UnknownTaskError(TaskMemoryError, KeyError):
    """No task with that id is in the memory. ``.task_id`` is the id asked for."""

    task_id: Optional[int] = None

    def __init__(self, message: str, path: Optional[str] = None, task_id: Optional[int] = None) -> None:
        super().__init__(message, path)
        self.task_id = task_id

    def __reduce__(self):
        return (type(self), (str(self), self.path, self.task_id))
