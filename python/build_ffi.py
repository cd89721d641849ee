"""Emits the C source of the cffi extension `libsnow._ffi` (API mode).

The cdef is made from the public headers themselves: their own #include
lines dropped (they are given in dependency order) and the rest run through
the C preprocessor, which expands the parameter tables (snow/param.h) into
the def structs' fields and drops the C++ guards and the export macro. The
generated C includes the real header, so the compiler checks every
declaration against it: the bindings cannot drift from the library.

usage: build_ffi.py OUT.c --cc CC [ARG...] -- HEADER...
"""
import re
import subprocess
import sys

import cffi


def headers_to_cdef(cc: list, headers: list) -> str:
    text = []
    for path in headers:
        with open(path, encoding="utf-8") as f:
            text.append(re.sub(r"^\s*#\s*include[^\n]*", "", f.read(), flags=re.M))
    # -undef: no __GNUC__, so SNOW_API is empty; -P: no line markers.
    done = subprocess.run(cc + ["-E", "-P", "-undef", "-x", "c", "-"], input="\n".join(text),
                          capture_output=True, text=True, check=False)
    if done.returncode != 0:
        sys.exit(f"build_ffi.py: the preprocessor failed:\n{done.stderr}")
    return done.stdout


def main(argv):
    out = argv[1]
    if argv[2] != "--cc" or "--" not in argv:
        sys.exit(__doc__)
    split = argv.index("--")
    cc, headers = argv[3:split], argv[split + 1:]
    ffi = cffi.FFI()
    ffi.cdef(headers_to_cdef(cc, headers))
    # The progress hook of libsnow._progress: Python code run between the C
    # stages' bands of work (reports, Ctrl-C).
    ffi.cdef('extern "Python" int _snow_progress_py(void *, const char *, int64_t, int64_t);')
    ffi.set_source("libsnow._ffi", '#include "snow/snow.h"')
    ffi.emit_c_code(out)


if __name__ == "__main__":
    main(sys.argv)
