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
    └── InternalError(RuntimeError)  a bug in the core (a Rust panic caught at the boundary)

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
