"""libsnow status codes as Python exceptions.

Every exception subclasses both SnowError and the builtin a user would
catch (ValueError, OSError, MemoryError, RuntimeError)."""
from ._ffi import ffi, lib


class SnowError(Exception):
    """Base of every libsnow error; `.status` is the C status name (an
    error raised by the Python layer carries its class's status)."""

    status = "SNOW_ERR_INTERNAL"


class SnowValueError(SnowError, ValueError):
    """A parameter or a file's content is invalid."""

    status = "SNOW_ERR_ARGUMENT"


class SnowFormatError(SnowValueError):
    """A scene file breaks the format (SPEC section 2)."""

    status = "SNOW_ERR_FORMAT"


class SnowLimitError(SnowValueError):
    """Dimensions overflow or exceed the memory limit."""

    status = "SNOW_ERR_LIMIT"


class SnowUnstableError(SnowValueError):
    """The chosen step breaks a scheme's stability limit."""

    status = "SNOW_ERR_UNSTABLE"


class SnowIOError(SnowError, OSError):
    """A file cannot be opened, read, written or renamed."""

    status = "SNOW_ERR_IO"


class SnowMemoryError(SnowError, MemoryError):
    """An allocation failed."""

    status = "SNOW_ERR_NOMEM"


class SnowStateError(SnowError, RuntimeError):
    """The scene lacks what the call needs, was closed, or is busy with a stage."""

    status = "SNOW_ERR_STATE"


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


def _int_range(ctype):
    bits = 8 * ffi.sizeof(ctype)
    if ffi.cast(ctype, -1) < 0:
        return -2 ** (bits - 1), 2 ** (bits - 1) - 1
    return 0, 2 ** bits - 1


def set_field(struct, name, value, stage):
    """struct.name = value; a value the C field cannot hold (a negative
    seed, a count beyond its integer type, a string for a number) raises
    SnowValueError naming the parameter and the range, like the C checks."""
    try:
        setattr(struct, name, value)
    except OverflowError:
        kind = ffi.typeof(struct)
        kind = kind.item if kind.kind == "pointer" else kind
        ctype = dict(kind.fields)[name].type
        lo, hi = _int_range(ctype)
        raise SnowValueError(f"{stage}: {name} = {value} is outside the allowed range {lo}..{hi}") from None
    except TypeError as e:
        raise SnowValueError(f"{stage}: {name} = {value!r} has the wrong type ({e})") from None


def check(rc):
    """Raises the exception for a failed C call (rc != SNOW_OK)."""
    if rc == lib.SNOW_OK:
        return
    cls = _BY_STATUS.get(rc, SnowInternalError)
    message = ffi.string(lib.snow_last_error()).decode("utf-8", "replace")
    err = cls(message)
    err.status = ffi.string(lib.snow_status_name(rc)).decode()
    raise err
