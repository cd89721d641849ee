"""The specification is in the repository: every "SPEC section N", "SPEC §N"
or "SPEC N[.M]" cited in the sources and documents names a section that
docs/spec.md has (its header says those citations mean it)."""
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
CITATION = re.compile(r"SPEC(?: section| §|§| )\s*(\d+(?:\.\d+)?)")
HEADING = re.compile(r"^#{2,3} (\d+(?:\.\d+)?)\.? ", re.M)
SOURCES = ("libsnow", "include", "tools", "python/libsnow", "docs", "tests", "bench", "examples", "fuzz")
SUFFIXES = {".c", ".h", ".cpp", ".py", ".md", ".inc"}


def citations():
    for folder in SOURCES:
        for path in sorted((ROOT / folder).rglob("*")):
            if path.suffix in SUFFIXES and path.is_file():
                for number in CITATION.findall(path.read_text(errors="replace")):
                    yield path.relative_to(ROOT), number


def test_spec_sections_keep_the_numbers_the_code_cites():
    sections = set(HEADING.findall((ROOT / "docs" / "spec.md").read_text()))
    assert {"1", "2", "3", "3.1", "3.2", "4", "5", "6", "7"} <= sections
    found = list(citations())
    assert len(found) > 80  # the comments and documents do cite it
    missing = sorted({(str(p), n) for p, n in found if n not in sections})
    assert not missing, f"citations of sections docs/spec.md does not have: {missing}"


def test_readme_points_at_the_spec_in_the_repository():
    text = (ROOT / "README.md").read_text()
    assert "docs/spec.md" in text
    assert "../shared/SPEC.md" not in text
