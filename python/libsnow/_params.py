"""The C parameter tables (include/snow/param.h) seen from Python.

Every stage's keywords, their defaults, bounds, units and help come from
`snow_<stage>_param(i, &info)`, so `help(libsnow.melt)`, `snowtool melt
--help` and the tables in docs/ show the same thing (tests/python/
test_params.py checks it). Keywords are the C field names.

    python -m libsnow._docs docs      # rewrite the marked tables in docs/*.md
"""
import functools
import re
import sys
from typing import NamedTuple

from ._errors import SnowValueError, check, set_field
from ._ffi import ffi, lib

TYPE_NAMES = {lib.SNOW_PARAM_INT: "int", lib.SNOW_PARAM_INT64: "int", lib.SNOW_PARAM_SEED: "int",
              lib.SNOW_PARAM_DOUBLE: "float", lib.SNOW_PARAM_VEC3: "(x, y, z)", lib.SNOW_PARAM_BOOL: "bool",
              lib.SNOW_PARAM_CHOICE: "str", lib.SNOW_PARAM_STRING: "str"}


class Param(NamedTuple):
    name: str
    type: int          # lib.SNOW_PARAM_*
    lower: float
    upper: float
    lower_open: bool
    upper_open: bool
    nan_allowed: bool
    unit: str
    choices: tuple     # CHOICE: the names, value i is choices[i]
    help: str
    range: str         # the allowed values as every interface writes them
    default_text: str  # the default as snowtool --help writes it
    default: object    # the default as a Python value

    def line(self):
        """The one line every interface shows: help, unit, default, range."""
        unit = f", {self.unit}" if self.unit else ""
        return f"{self.help}{unit} (default {self.default_text}; {self.range})"


def _text(fn, *args):
    n = fn(*args, ffi.NULL, 0)
    buf = ffi.new("char[]", n + 1)
    fn(*args, buf, n + 1)
    return ffi.string(buf).decode()


def _value(info, struct):
    """The field's value in `struct` as Python: CHOICE as its name, VEC3 a tuple."""
    value = getattr(struct, ffi.string(info.name).decode())
    if info.type == lib.SNOW_PARAM_VEC3:
        return tuple(value)
    if info.type == lib.SNOW_PARAM_CHOICE:
        names = ffi.string(info.choices).decode().split("|")
        return names[value] if 0 <= value < len(names) else value
    if info.type == lib.SNOW_PARAM_STRING:
        return None if value == ffi.NULL else ffi.string(value).decode()
    return value


@functools.lru_cache(maxsize=None)
def table(stage):
    """The rows of snow_<stage>_def, in table order (a tuple of Param)."""
    count = getattr(lib, f"snow_{stage}_param_count")()
    get = getattr(lib, f"snow_{stage}_param")
    default = ffi.new(f"snow_{stage}_def *", getattr(lib, f"snow_{stage}_def_default")())
    rows = []
    for i in range(count):
        info = ffi.new("snow_param_info *")
        check(get(i, info))
        choices = ffi.string(info.choices).decode()
        rows.append(Param(
            name=ffi.string(info.name).decode(), type=info.type, lower=info.lower, upper=info.upper,
            lower_open=bool(info.lower_open), upper_open=bool(info.upper_open), nan_allowed=bool(info.nan_allowed),
            unit=ffi.string(info.unit).decode(), choices=tuple(choices.split("|")) if choices else (),
            help=ffi.string(info.help).decode(), range=_text(lib.snow_param_format_range, info),
            default_text=_text(lib.snow_param_format_value, info, default), default=_value(info, default)))
    return tuple(rows)


def names(stage):
    """The keyword names of a stage, in table order."""
    return tuple(p.name for p in table(stage))


def values(stage, struct):
    """{name: value} of a def struct (CHOICE as names, VEC3 as tuples)."""
    out = {}
    for i, p in enumerate(table(stage)):
        info = ffi.new("snow_param_info *")
        check(getattr(lib, f"snow_{stage}_param")(i, info))
        out[p.name] = _value(info, struct)
    return out


def apply(stage, struct, params, caller):
    """Sets the keywords `params` on a def struct; an unknown keyword is a
    TypeError naming `caller`, a bad value a SnowValueError with its range
    (the C check, snow_param_check)."""
    rows = {p.name: (i, p) for i, p in enumerate(table(stage))}
    for name, value in params.items():
        if name not in rows:
            raise TypeError(f"{caller}() got an unexpected keyword argument '{name}' "
                            f"(allowed: {', '.join(rows)})")
        i, p = rows[name]
        info = ffi.new("snow_param_info *")
        check(getattr(lib, f"snow_{stage}_param")(i, info))
        if p.type == lib.SNOW_PARAM_CHOICE and isinstance(value, str):
            check(lib.snow_param_set_text(info, struct, value.encode()))
            continue
        if p.type == lib.SNOW_PARAM_BOOL and not isinstance(value, bool) and value not in (0, 1):
            raise SnowValueError(f"{stage}: {name} = {value!r} is not a bool (allowed true|false)")
        if p.type == lib.SNOW_PARAM_VEC3:
            value = tuple(value)
            if len(value) != 3:
                raise SnowValueError(f"{stage}: {name} must have 3 components (x, y, z), got {len(value)}")
        set_field(struct, name, value, stage)
        check(lib.snow_param_check(info, struct, stage.encode()))


def doc(stage):
    """The parameter list for a docstring: one line per keyword."""
    width = max(len(p.name) for p in table(stage))
    return "\n".join(f"    {p.name:<{width}}  {p.line()}" for p in table(stage))


def markdown(stage, flag_prefix=None):
    """The docs/ table of a stage's parameters; with flag_prefix (e.g. "" or
    "camera-") a column of snowtool's flag for each."""
    head = ["parameter"] + (["flag"] if flag_prefix is not None else []) + ["type", "default", "allowed", "unit",
                                                                             "meaning"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for p in table(stage):
        cells = [f"`{p.name}`"]
        if flag_prefix is not None:
            flag = (flag_prefix + p.name).replace("_", "-")
            cells.append(f"`--[no-]{flag}`" if p.type == lib.SNOW_PARAM_BOOL else f"`--{flag}`")
        cells += [TYPE_NAMES[p.type], f"`{p.default_text}`", f"`{p.range}`".replace("|", "\\|"), p.unit,
                  p.help.replace("|", "\\|")]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


# A marked table: "<!-- params:STAGE begin ... -->" with flags, or
# "<!-- params:STAGE:PREFIX begin ... -->" with flags --PREFIXname, or
# "<!-- params:STAGE:- begin ... -->" for a def snowtool has no flags for.
MARK_BEGIN, MARK_END = "<!-- params:{} begin (python -m libsnow._docs docs) -->", "<!-- params:{} end -->"


def rewrite_docs(text):
    """`text` with every marked table replaced by markdown(stage)."""
    out, pos = [], 0
    while True:
        # A mark starts its line (one quoted in a sentence is text).
        found = re.compile(r"^<!-- params:", re.M).search(text, pos)
        start = found.start() if found else -1
        if start < 0:
            out.append(text[pos:])
            return "".join(out)
        stage = text[start + len("<!-- params:"):].split(" ", 1)[0]
        begin, end = MARK_BEGIN.format(stage), MARK_END.format(stage)
        stop = text.find(end, start)
        if not text.startswith(begin, start) or stop < 0:
            raise ValueError(f"docs: the table marks of '{stage}' must be '{begin}' ... '{end}'")
        name, _, prefix = stage.partition(":")
        out.append(text[pos:start] + begin + "\n" + markdown(name, None if prefix == "-" else prefix) + end)
        pos = stop + len(end)
