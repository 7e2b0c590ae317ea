"""The exceptions diamesh raises: one class per status code of the library
and of the server, each carrying the library's message.

Every class derives from :class:`diamesh.Error` and from the built-in
exception a Python user would catch for that case:

=====================  ==============================  =====================
status code            class                           also a
=====================  ==============================  =====================
INVALID_ARGUMENT       InvalidArgumentError            ValueError
OUT_OF_RANGE           OutOfRangeError                 ValueError
NOT_FOUND              NotFoundError                   KeyError
ALREADY_EXISTS         AlreadyExistsError              ValueError
FAILED_PRECONDITION    FailedPreconditionError         RuntimeError
RESOURCE_EXHAUSTED     ResourceExhaustedError          MemoryError
UNAVAILABLE            UnavailableError                ConnectionError
DEADLINE_EXCEEDED      DeadlineExceededError           TimeoutError
PERMISSION_DENIED      PermissionDeniedError           PermissionError
UNAUTHENTICATED        UnauthenticatedError            PermissionError
DATA_LOSS              DataLossError                   OSError
CANCELLED              CancelledError                  RuntimeError
(any other)            Error                           -
=====================  ==============================  =====================

``err.code`` is the status code's name, ``str(err)`` the message.
"""


class Error(Exception):
    """Base of every diamesh error. ``code``: the status code's name."""

    code = "UNKNOWN"

    def __init__(self, message, code=None):
        super().__init__(message)
        if code is not None:
            self.code = code

    def __str__(self):
        return str(self.args[0]) if self.args else ""


class InvalidArgumentError(Error, ValueError):
    """A bad argument: an array, a name, a value out of its range."""
    code = "INVALID_ARGUMENT"


class OutOfRangeError(Error, ValueError):
    """A version or position past what exists."""
    code = "OUT_OF_RANGE"


class NotFoundError(Error, KeyError):
    """No such mesh, file or service."""
    code = "NOT_FOUND"


class AlreadyExistsError(Error, ValueError):
    """The name is taken."""
    code = "ALREADY_EXISTS"


class FailedPreconditionError(Error, RuntimeError):
    """The operation does not apply to the object in its state."""
    code = "FAILED_PRECONDITION"


class ResourceExhaustedError(Error, MemoryError):
    """Past a size limit (of the library, the server or the memory budget)."""
    code = "RESOURCE_EXHAUSTED"


class UnavailableError(Error, ConnectionError):
    """The server cannot be reached, or cannot serve now."""
    code = "UNAVAILABLE"


class DeadlineExceededError(Error, TimeoutError):
    """The call's deadline passed."""
    code = "DEADLINE_EXCEEDED"


class PermissionDeniedError(Error, PermissionError):
    """Not allowed (a file that cannot be written, a refused call)."""
    code = "PERMISSION_DENIED"


class UnauthenticatedError(Error, PermissionError):
    """The server wants a (different) token."""
    code = "UNAUTHENTICATED"


class DataLossError(Error, OSError):
    """Stored data is corrupt."""
    code = "DATA_LOSS"


class CancelledError(Error, RuntimeError):
    """The call was cancelled."""
    code = "CANCELLED"


_BY_CODE = {cls.code: cls for cls in (
    InvalidArgumentError, OutOfRangeError, NotFoundError, AlreadyExistsError,
    FailedPreconditionError, ResourceExhaustedError, UnavailableError,
    DeadlineExceededError, PermissionDeniedError, UnauthenticatedError,
    DataLossError, CancelledError)}


def error_for(code, message):
    """The exception (not raised) for a status code's name and a message."""
    return _BY_CODE.get(code, Error)(message, code)


__all__ = ["Error", "error_for"] + [cls.__name__ for cls in _BY_CODE.values()]
