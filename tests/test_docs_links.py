"""The documentation holds together in a clone of the repository (issue 14): every relative
Markdown link in README.md and docs/*.md points to a file of the repository (and, with a
``#fragment`` into a Markdown file, to one of its headings), and no page sends the reader to
``shared/`` (the seed's digest, the design notes, the data folder), which a clone does not have:
what a user needs of the seed paper is in docs/seed-paper.md."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]

# [text](target) and ![alt](target), the text possibly over several lines or holding [brackets]
LINK = re.compile(r"!?\[(?:[^\[\]]|\[[^\[\]]*\])*\]\(\s*<?([^)\s>]+)>?(?:\s+\"[^\"]*\")?\s*\)")
FENCE = re.compile(r"^(```|~~~).*?^\1[^\n]*$", re.S | re.M)
# what only the outside-the-repository folder holds
OUTSIDE = re.compile(r"shared/|\bSPEC\.md\b|\bSPEC §|\bDESIGN\.md\b|\bseed/000")


def _prose(text: str) -> str:
    """``text`` without fenced code blocks and inline code spans (whose brackets are not links)."""
    return re.sub(r"`[^`\n]*`", "", FENCE.sub("", text))


def _slug(heading: str) -> str:
    """GitHub's anchor of a heading: lower case, punctuation dropped, spaces as hyphens."""
    text = re.sub(r"<[^>]+>", "", heading).strip().lower()
    return re.sub(r"[^\w\- ]", "", text).replace(" ", "-")


def _anchors(path: Path) -> set[str]:
    seen: dict[str, int] = {}
    out = set()
    for m in re.finditer(r"^#{1,6}\s+(.*?)\s*#*\s*$", FENCE.sub("", path.read_text()), re.M):
        s = _slug(m.group(1))
        k = seen.get(s, 0)
        seen[s] = k + 1
        out.add(s if k == 0 else f"{s}-{k}")
    out |= set(re.findall(r"<a\s+(?:id|name)=\"([^\"]+)\"", path.read_text()))
    return out


def _links(doc: Path) -> list[str]:
    return [m.group(1) for m in LINK.finditer(_prose(doc.read_text()))]


def test_the_pages_have_links_to_check():
    assert (ROOT / "docs" / "seed-paper.md").is_file()
    assert sum(len(_links(d)) for d in DOCS) > 40
    assert "docs/seed-paper.md" in _links(ROOT / "README.md")


@pytest.mark.parametrize("doc", DOCS, ids=[d.name for d in DOCS])
def test_relative_links_point_into_the_repository(doc):
    broken = []
    for target in _links(doc):
        if re.match(r"^[a-zA-Z][a-zA-Z0-9+.-]*:", target):  # https:, mailto:
            continue
        path, _, fragment = target.partition("#")
        file = (doc.parent / path).resolve() if path else doc.resolve()
        if not file.is_relative_to(ROOT) or not file.exists():
            broken.append(f"{target}: no such file in the repository")
        elif fragment and file.suffix == ".md" and fragment not in _anchors(file):
            broken.append(f"{target}: no heading #{fragment} in {file.relative_to(ROOT)}")
    assert not broken, f"{doc.relative_to(ROOT)}: " + "; ".join(broken)


@pytest.mark.parametrize("doc", DOCS, ids=[d.name for d in DOCS])
def test_no_page_sends_the_reader_outside_the_repository(doc):
    hits = [f"line {n}: {line.strip()}" for n, line in enumerate(doc.read_text().splitlines(), 1) if OUTSIDE.search(line)]
    assert not hits, f"{doc.relative_to(ROOT)} refers to files a clone does not have: " + "; ".join(hits)
