"""Emits the C source of the cffi extension `libsnow._ffi` (API mode).

The cdef is made from the public headers themselves (preprocessor lines,
C++ guards and the export macro removed), and the generated C includes the
real header, so the compiler checks every declaration against it: the
bindings cannot drift from the library.

usage: build_ffi.py OUT.c HEADER...
"""
import re
import sys

import cffi


def header_to_cdef(text: str) -> str:
    text = re.sub(r"/\*.*?\*/", "", text, flags=re.S)
    text = re.sub(r"//[^\n]*", "", text)
    lines, skip_cplusplus = [], 0
    for line in text.splitlines():
        stripped = line.strip()
        if stripped.startswith("#ifdef __cplusplus"):
            skip_cplusplus = 1
            continue
        if skip_cplusplus:
            if stripped.startswith("#endif"):
                skip_cplusplus = 0
            continue
        if stripped.startswith("#"):
            continue
        lines.append(line.replace("SNOW_API ", ""))
    return "\n".join(lines)


def main(argv):
    out, headers = argv[1], argv[2:]
    ffi = cffi.FFI()
    for path in headers:
        with open(path, encoding="utf-8") as f:
            ffi.cdef(header_to_cdef(f.read()))
    # The progress hook of libsnow._progress: Python code run between the C
    # stages' bands of work (reports, Ctrl-C).
    ffi.cdef('extern "Python" int _snow_progress_py(void *, const char *, int64_t, int64_t);')
    ffi.set_source("libsnow._ffi", '#include "snow/snow.h"')
    ffi.emit_c_code(out)


if __name__ == "__main__":
    main(sys.argv)
