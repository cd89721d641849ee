"""Rewrites the parameter tables marked in docs/*.md from the C tables
(libsnow._params):

    python -m libsnow._docs docs
"""
import pathlib
import sys

from ._params import rewrite_docs


def main(argv):
    if len(argv) != 2:
        sys.exit("usage: python -m libsnow._docs DOCS_DIR")
    for path in sorted(pathlib.Path(argv[1]).glob("*.md")):
        old = path.read_text(encoding="utf-8")
        new = rewrite_docs(old)
        if new != old:
            path.write_text(new, encoding="utf-8")
            print(f"updated {path}")


if __name__ == "__main__":
    main(sys.argv)
