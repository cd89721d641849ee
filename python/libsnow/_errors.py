"""libsnow status codes as Python exceptions.

Every exception subclasses both SnowError and the builtin a user would
catch (ValueError, OSError, MemoryError, RuntimeError)."""
from ._ffi import ffi, lib


class SnowError(Exception):
    """Base of every libsnow error; `.status` is the C status name."""

    status = "SNOW_ERR_INTERNAL"


class SnowValueError(SnowError, ValueError):
    """A parameter or a file's content is invalid."""


class SnowFormatError(SnowValueError):
    """A scene file breaks the format (SPEC section 2)."""


class SnowLimitError(SnowValueError):
    """Dimensions overflow or exceed the memory limit."""


class SnowUnstableError(SnowValueError):
    """The chosen step breaks a scheme's stability limit."""


class SnowIOError(SnowError, OSError):
    """A file cannot be opened, read, written or renamed."""


class SnowMemoryError(SnowError, MemoryError):
    """An allocation failed."""


class SnowStateError(SnowError, RuntimeError):
    """The scene lacks what the call needs."""


class SnowInternalError(SnowError, RuntimeError):
    """A bug, or a library failure libsnow cannot name."""


class SnowWarning(UserWarning):
    """Something a caller should know, that is not an error (a sun below the horizon)."""


_BY_STATUS = {
    lib.SNOW_ERR_ARGUMENT: SnowValueError,
    lib.SNOW_ERR_DEF: SnowValueError,
    lib.SNOW_ERR_NOMEM: SnowMemoryError,
    lib.SNOW_ERR_IO: SnowIOError,
    lib.SNOW_ERR_FORMAT: SnowFormatError,
    lib.SNOW_ERR_LIMIT: SnowLimitError,
    lib.SNOW_ERR_UNSTABLE: SnowUnstableError,
    lib.SNOW_ERR_STATE: SnowStateError,
    lib.SNOW_ERR_INTERNAL: SnowInternalError,
}


def check(rc):
    """Raises the exception for a failed C call (rc != SNOW_OK)."""
    if rc == lib.SNOW_OK:
        return
    cls = _BY_STATUS.get(rc, SnowInternalError)
    message = ffi.string(lib.snow_last_error()).decode("utf-8", "replace")
    err = cls(message)
    err.status = ffi.string(lib.snow_status_name(rc)).decode()
    raise err
