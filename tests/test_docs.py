"""The documentation says each thing once: no paragraph and no section heading of README.md,
CHANGELOG.md or docs/*.md appears twice in its file (a merge once left stale second copies of three
sections of docs/physics.md behind the current ones)."""

from __future__ import annotations

import collections
from pathlib import Path

import pytest

ROOT = Path(__file__).parent.parent
DOCS = sorted([ROOT / "README.md", ROOT / "CHANGELOG.md", *(ROOT / "docs").glob("*.md")])
MIN_CHARS = 80  # shorter paragraphs (a table rule, "Returns", a one-line example) may repeat


def _repeated(items: list[str]) -> list[str]:
    return [item for item, count in collections.Counter(items).items() if count > 1]


@pytest.mark.parametrize("path", DOCS, ids=lambda p: p.name)
def test_no_paragraph_or_section_heading_twice(path):
    text = path.read_text()
    paragraphs = [p.strip() for p in text.split("\n\n") if len(p.strip()) >= MIN_CHARS]
    assert not _repeated(paragraphs), [p[:80] for p in _repeated(paragraphs)]
    assert not _repeated(_headings(text)), _repeated(_headings(text))


def _headings(text: str) -> list[str]:
    """Every "## " heading, and every "### " heading under its "## " one (a changelog's "### Added" may
    recur under another release)."""
    out, part = [], ""
    for line in text.splitlines():
        if line.startswith("## "):
            part = line
            out.append(line)
        elif line.startswith("### "):
            out.append(f"{part} / {line}")
    return out


def test_the_check_sees_a_repeated_section():
    section = "### A section\n\n" + "A paragraph long enough to count as one of the documentation. " * 2
    assert _repeated([section, section]) == [section]
    assert _repeated([section, section + " changed"]) == []
    assert _repeated(_headings("## 1\n### Added\n## 2\n### Added\n")) == []
    assert _repeated(_headings("## 1\n### Added\ntext\n### Added\n")) == ["## 1 / ### Added"]
