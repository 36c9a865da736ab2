"""The theory pages in ``docs/``: every citation tag in the code resolves, and every relative Markdown link works.

Citation tags are the references the code gives for its formulas: sections of the project's reconstruction of the
seed papers (``SPEC I.6``, ``SPEC II.3-II.5``), its ambiguity and fix items (``AMB-001-3``, ``FIX-000-1``), and the
seed papers' own numbering (``seed 001 eq. (26)``, ``seed 000 Appendix B``, ``seed 001 §4.1``, ``seed 001 Fig. 3``,
and a bare ``eq. (9)`` inside a module about one paper). A tag resolves when it appears in a heading of a
``docs/*.md`` page (so its anchor is stable), or when the citation-key table of ``docs/README.md`` has a row for it
whose links lead to an existing page and heading. Pure text processing: no import of the package.
"""

from __future__ import annotations

import re
from functools import cache
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
CODE_DIRS = ("vs_gym", "baselines", "agents", "benchmarks")
PAGES = ("README.md", "conventions.md", "features.md", "navigation-function.md", "planned-ibvs.md",
         "deviations.md", "architecture.md", "agents.md")

_DASH = r"\s*[-\u2013\u2014]\s*"
#: ``SPEC I.6``, ``SPEC part I``, ``SPEC II.2-II.3`` (both ends of a range are tags)
SPEC_RE = re.compile(rf"\bSPEC\s+(?:part\s+)?([IVX]+(?:\.\d+)?)(?!\w|\.\d)(?:{_DASH}([IVX]+\.\d+)(?!\w|\.\d))?")
#: ``FIX-000-1``, ``AMB-001-13``; a malformed short form such as ``AMB-013`` is captured too (and cannot resolve)
ITEM_RE = re.compile(r"\b(FIX|AMB)-(\d+)(?:-(\d+))?\b")
#: ``seed 001``, ``seed paper 000``, ``paper 001``, ``seed 000's``, then optionally what follows
SEED_RE = re.compile(r"\b(?:seed|paper)\s+(?:paper\s+)?(00[01])\b(?:'s)?", re.IGNORECASE)
SEED_TAIL_RE = re.compile(
    rf"""\s*,?\s*(?:
        eqs?\.\s*\((?P<e1>\d+)\)(?:{_DASH}\((?P<e2>\d+)\))?
      | (?:section|sec\.|§)\s*(?P<sec>\d+(?:\.\d+)*)
      | Appendix\s+(?P<app>[A-Z])\b
      | Fig(?:ure|s?\.)\s*(?P<fig>\d+)
      | Table\s+(?P<tab>\d+)
    )""",
    re.IGNORECASE | re.VERBOSE,
)
#: an equation number without the paper: ``eq. (9)``, ``eqs. (4)-(6)``
BARE_EQ_RE = re.compile(rf"(?<![\w.])eqs?\.\s*\((\d+)\)(?:{_DASH}\((\d+)\))?", re.IGNORECASE)
#: a section sign, figure or table without the paper: ``§3.2``, ``Fig. 3(d)``, ``Figs. 4/5``, ``Table 1``
BARE_SEC_RE = re.compile(r"(?<!\w)§\s*(\d+(?:\.\d+)*)")
BARE_FIG_RE = re.compile(r"(?<![\w.])Fig(?:ure|s?\.)\s*(\d+)")
BARE_TABLE_RE = re.compile(r"(?<![\w.])Table\s+(\d+)\b")
BARE_APPENDIX_RE = re.compile(r"(?<![\w.])Appendix\s+([A-Z])\b")
#: the bare forms, which resolve through either seed paper
BARE_PREFIXES = ("eq. ", "§", "Fig. ", "Table ", "Appendix ")

LINK_RE = re.compile(r"(?<!!)\[(?:[^\]\[]|\[[^\]]*\])*\]\(([^)\s]+)(?:\s+\"[^\"]*\")?\)")
IMAGE_RE = re.compile(r"!\[[^\]]*\]\(([^)\s]+)\)")
HEADING_RE = re.compile(r"^(#{1,6})\s+(.*?)\s*#*\s*$")


def _range(a: str, b: str | None) -> list[int]:
    lo = int(a)
    hi = int(b) if b else lo
    return list(range(lo, hi + 1)) if lo <= hi <= lo + 12 else [lo]


def tags_in_text(text: str) -> set[str]:
    """Canonical citation tags cited in ``text``."""
    tags: set[str] = set()
    for m in SPEC_RE.finditer(text):
        tags.update(f"SPEC {g}" for g in m.groups() if g)
    for m in ITEM_RE.finditer(text):
        kind, paper, num = m.groups()
        tags.add(f"{kind}-{paper}-{num}" if num else f"{kind}-{paper}")
    for m in SEED_RE.finditer(text):
        seed = f"seed {m.group(1)}"
        t = SEED_TAIL_RE.match(text, m.end())
        if t is None:
            tags.add(seed)
        elif t.group("e1"):
            tags.update(f"{seed} eq. ({k})" for k in _range(t.group("e1"), t.group("e2")))
        elif t.group("sec"):
            tags.add(f"{seed} §{t.group('sec')}")
        elif t.group("app"):
            tags.add(f"{seed} Appendix {t.group('app').upper()}")
        elif t.group("fig"):
            tags.add(f"{seed} Fig. {t.group('fig')}")
        else:
            tags.add(f"{seed} Table {t.group('tab')}")
    for m in BARE_EQ_RE.finditer(text):
        tags.update(f"eq. ({k})" for k in _range(*m.groups()))
    for m in BARE_SEC_RE.finditer(text):
        tags.add(f"§{m.group(1)}")
    for m in BARE_FIG_RE.finditer(text):
        tags.add(f"Fig. {m.group(1)}")
    for m in BARE_TABLE_RE.finditer(text):
        tags.add(f"Table {m.group(1)}")
    for m in BARE_APPENDIX_RE.finditer(text):
        tags.add(f"Appendix {m.group(1)}")
    return tags


def code_files() -> list[Path]:
    return sorted(p for d in CODE_DIRS for p in (ROOT / d).rglob("*.py") if "__pycache__" not in p.parts)


@cache
def code_tags() -> dict[str, tuple[str, ...]]:
    """tag -> the files (relative paths) that cite it."""
    found: dict[str, list[str]] = {}
    for p in code_files():
        for tag in tags_in_text(p.read_text(encoding="utf-8", errors="replace")):
            found.setdefault(tag, []).append(str(p.relative_to(ROOT)))
    return {k: tuple(v) for k, v in found.items()}


# ---------------------------------------------------------------------------------------------- Markdown helpers
def _strip_code(text: str) -> str:
    """``text`` without fenced code blocks and inline code spans (links inside them are not links)."""
    out, fence = [], None
    for line in text.splitlines():
        s = line.lstrip()
        if fence is None and (s.startswith("```") or s.startswith("~~~")):
            fence = s[:3]
            out.append("")
            continue
        if fence is not None:
            if s.startswith(fence):
                fence = None
            out.append("")
            continue
        out.append(re.sub(r"`[^`]*`", "", line))
    return "\n".join(out)


def slugify(heading: str) -> str:
    """GitHub's anchor of a heading: lower case, punctuation dropped (``-`` and ``_`` kept), spaces to ``-``."""
    text = re.sub(r"<[^>]+>", "", heading)
    text = re.sub(r"\[([^\]]*)\]\([^)]*\)", r"\1", text)  # a link in a heading contributes its text
    return re.sub(r"[^\w\- ]", "", text.strip().lower()).replace(" ", "-")


@cache
def headings(path: Path) -> tuple[tuple[str, str], ...]:
    """``(heading text, anchor)`` of a Markdown file, with GitHub's ``-1``, ``-2`` suffixes for repeats."""
    out, seen = [], {}
    fence = None
    for line in path.read_text(encoding="utf-8").splitlines():
        s = line.lstrip()
        if s.startswith("```") or s.startswith("~~~"):
            fence = None if fence is not None and s.startswith(fence) else (fence or s[:3])
            continue
        if fence is not None:
            continue
        m = HEADING_RE.match(line)
        if m:
            text = m.group(2)
            base = slugify(text)
            n = seen.get(base, 0)
            seen[base] = n + 1
            out.append((text, base if n == 0 else f"{base}-{n}"))
    return tuple(out)


def link_problem(src: Path, target: str) -> str | None:
    """None when the relative link ``target`` written in ``src`` works, else why not."""
    if re.match(r"^[a-z][a-z0-9+.-]*:", target, re.IGNORECASE) or target.startswith("//"):
        return None  # external (http:, https:, mailto:)
    path, _, anchor = target.partition("#")
    dest = (src.parent / path).resolve() if path else src.resolve()
    if not dest.exists():
        return f"{target}: {dest.relative_to(ROOT) if dest.is_relative_to(ROOT) else dest} does not exist"
    if anchor and dest.suffix == ".md":
        if anchor not in {a for _, a in headings(dest)}:
            return f"{target}: no heading with anchor #{anchor} in {dest.name}"
    return None


def _tag_pattern(tag: str) -> re.Pattern[str]:
    return re.compile(r"(?<![\w.-])" + re.escape(tag) + r"(?![\w-])(?!\.\d)")


@cache
def doc_headings() -> tuple[tuple[str, str, str], ...]:
    """``(page, heading text, anchor)`` over ``docs/*.md``."""
    return tuple((p.name, t, a) for p in sorted(DOCS.glob("*.md")) for t, a in headings(p))


@cache
def citation_key() -> dict[str, tuple[str, ...]]:
    """tag -> the link targets of its row in the citation-key table of ``docs/README.md``."""
    rows: dict[str, tuple[str, ...]] = {}
    in_key, header = False, ""
    for line in (DOCS / "README.md").read_text(encoding="utf-8").splitlines():
        m = HEADING_RE.match(line)
        if m:
            in_key = slugify(m.group(2)) == "citation-key"
            continue
        if not (in_key and line.lstrip().startswith("|")):
            continue
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        tag = re.sub(r"\s+", " ", cells[0].replace("`", "")).strip()
        if all(set(c) <= set("-: ") for c in cells):  # the separator: the row before it was the header
            rows.pop(header, None)
            continue
        header = tag
        rows[tag] = tuple(LINK_RE.findall(" | ".join(cells[1:])))
    return rows


def resolves(tag: str) -> bool:
    pat = _tag_pattern(tag)
    if any(pat.search(text) for _, text, _ in doc_headings()):
        return True
    links = citation_key().get(tag)
    if links:
        return all(link_problem(DOCS / "README.md", t) is None for t in links)
    if tag.startswith(BARE_PREFIXES):  # a bare number resolves through either seed paper
        return any(resolves(f"seed {n} {tag}") for n in ("000", "001"))
    return False


# ---------------------------------------------------------------------------------------------- tests
def test_docs_pages_exist() -> None:
    missing = [p for p in PAGES if not (DOCS / p).is_file()]
    assert not missing, f"missing docs pages: {missing}"


def test_tag_patterns() -> None:
    text = ("(SPEC I.4-I.8, seed 001 eqs. (2)-(4); SPEC part I) AMB-001-13, FIX-000-1, AMB-013; "
            "Seed paper 000's chart; seed 000, section 2.1; seed 000 Appendix B, eqs. (11)-(12); seed 001 §4.1; "
            "seed 001 Fig. 3(d); SPEC II.14 not SPEC II.1x; SPEC FIX-000-2")
    assert tags_in_text(text) == {
        "SPEC I.4", "SPEC I.8", "SPEC I", "SPEC II.14", "seed 001 eq. (2)", "seed 001 eq. (3)", "seed 001 eq. (4)",
        "AMB-001-13", "FIX-000-1", "AMB-013", "FIX-000-2", "seed 000", "seed 000 §2.1", "seed 000 Appendix B",
        "eq. (2)", "eq. (3)", "eq. (4)", "eq. (11)", "eq. (12)", "seed 001 §4.1", "§4.1", "seed 001 Fig. 3",
        "Fig. 3", "Appendix B",
    }
    assert slugify("SPEC I.4: model-space NF, eqs. (2)-(3)") == "spec-i4-model-space-nf-eqs-2-3"
    assert slugify("AMB-001-13: meaning of the experiment's R, t") == "amb-001-13-meaning-of-the-experiments-r-t"
    assert slugify("Seed 001 §4.1 scaled by 10 — metres") == "seed-001-41-scaled-by-10--metres"
    assert _tag_pattern("AMB-001-1").search("AMB-001-10: x") is None
    assert _tag_pattern("SPEC II.1").search("SPEC II.14: x") is None
    assert _tag_pattern("SPEC I").search("SPEC I.4: x") is None
    assert _tag_pattern("SPEC I").search("Navigation functions (seed 000, SPEC I)")


def test_code_cites_tags() -> None:
    """A sanity floor, so that a broken pattern cannot pass the resolution test by finding nothing."""
    tags = code_tags()
    assert sum(t.startswith("SPEC ") for t in tags) >= 10 and sum(t[:4] in ("FIX-", "AMB-") for t in tags) >= 10
    assert any(t.startswith("seed 00") for t in tags)


def test_every_citation_tag_in_the_code_resolves_in_docs() -> None:
    bad = {tag: files for tag, files in sorted(code_tags().items()) if not resolves(tag)}
    assert not bad, "citation tags with no docs heading or citation-key row:\n" + "\n".join(
        f"  {tag!r} cited in {', '.join(files[:3])}" for tag, files in bad.items())


def test_citation_key_rows_link_to_existing_headings() -> None:
    rows = citation_key()
    assert len(rows) >= 20, "docs/README.md needs a 'Citation key' table"
    bad = [f"{tag}: the row has no link to a page section" for tag, links in rows.items() if not links]
    bad += [f"{tag}: {why}" for tag, links in rows.items() for t in links
            if (why := link_problem(DOCS / "README.md", t))]
    assert not bad, "\n".join(bad)


@pytest.mark.parametrize("md", sorted({*(p.name for p in DOCS.glob("*.md")), "../README.md"}))
def test_relative_markdown_links_resolve(md: str) -> None:
    src = (DOCS / md).resolve()
    text = _strip_code(src.read_text(encoding="utf-8"))
    targets = LINK_RE.findall(text) + IMAGE_RE.findall(text)
    bad = [why for t in targets if (why := link_problem(src, t))]
    assert not bad, f"{src.relative_to(ROOT)}:\n" + "\n".join(bad)


def test_the_readme_headline_is_the_leaderboard_page_summary() -> None:
    """The README's leaderboard block and the page's Summary come from one `vs-gym leaderboard --out docs --readme
    README.md` run: a stale copy on either side fails here."""
    readme = (ROOT / "README.md").read_text()
    start, end = "<!-- leaderboard:summary:start -->", "<!-- leaderboard:summary:end -->"
    block = readme[readme.index(start) + len(start):readme.index(end)].strip()
    page = (DOCS / "leaderboard.md").read_text()
    summary = page[page.index("## Summary") + len("## Summary"):]
    summary = summary[:summary.index("\n## ")].strip()
    assert block.split("\n\nAll tables and figures:")[0].strip() == summary


def test_the_readme_is_a_front_page() -> None:
    """The README stays a front page: about 200 lines, no run dates, commit hashes or session words (history lives
    in CHANGELOG.md, measurements in generated docs/ pages)."""
    text = (ROOT / "README.md").read_text()
    assert len(text.splitlines()) <= 210
    assert not re.search(r"\b20\d\d-\d\d-\d\d\b", text), "a date in the README"
    # a hash: 7-40 hex digits with a letter and a digit (a plain number such as 1000000 is not one)
    assert not re.search(r"\b(?=[0-9a-f]*[a-f])(?=[0-9a-f]*[0-9])[0-9a-f]{7,40}\b", text), "a commit hash"
    assert not re.search(r"\b(this round|this session|last session|round \d+|session \d+)\b", text, re.I)


#: a leaderboard figure quoted on a page: the number, then ``<!-- lb: SUITE | POLICY | COLUMN -->`` (the suite's
#: table on docs/leaderboard.md, its row and column), e.g. ``18 %<!-- lb: pointsface-free-easy | zoo:pixels | success
#: % -->``; a row label matches with or without its "(trained on v1)" note
LB_FIGURE_RE = re.compile(r"(-?\d+(?:\.\d+)?)\s*(?:%|px|mm|°)?\s*<!-- lb: ([^|]+)\|([^|]+)\|([^>]+?)\s*-->")


def leaderboard_cells() -> dict[tuple[str, str], dict[str, str]]:
    """``(suite, policy) -> {column: value}`` of every per-suite table of docs/leaderboard.md."""
    out: dict[tuple[str, str], dict[str, str]] = {}
    suite, header = None, None
    for line in (DOCS / "leaderboard.md").read_text().splitlines():
        m = re.match(r"^#### (\S+)$", line)
        if m:
            suite, header = m.group(1), None
        elif suite and line.startswith("| policy |"):
            header = [c.strip() for c in line.strip("|").split("|")]
        elif suite and header and line.startswith("| ") and not line.startswith("|---"):
            row = [c.strip() for c in line.strip("|").split("|")]
            if len(row) == len(header):
                out[(suite, row[0].removesuffix(" (trained on v1)"))] = dict(zip(header[1:], row[1:]))
    return out


def test_quoted_leaderboard_figures_match_the_page() -> None:
    """Every leaderboard figure a page quotes with its cell (LB_FIGURE_RE) equals that cell of docs/leaderboard.md,
    to the digits quoted: a rerun that changes it fails here until the page is updated."""
    cells = leaderboard_cells()
    assert len(cells) > 100  # the parser reads the page
    quoted = 0
    for page in [ROOT / "README.md", *sorted(DOCS.glob("*.md"))]:
        for m in LB_FIGURE_RE.finditer(page.read_text()):
            value, suite, policy, column = m.group(1), *(g.strip() for g in m.groups()[1:])
            cell = cells.get((suite, policy))
            assert cell is not None, f"{page.name}: no leaderboard row {policy!r} in suite {suite!r}"
            assert column in cell, f"{page.name}: no column {column!r} (columns: {list(cell)})"
            decimals = len(value.partition(".")[2])
            assert f"{float(cell[column]):.{decimals}f}" == value, \
                f"{page.name}: {value} quoted for {suite} / {policy} / {column}; the leaderboard says {cell[column]}"
            quoted += 1
    assert quoted >= 10


def test_every_benchmarks_page_block_is_written_by_its_script() -> None:
    """docs/benchmarks.md's measured tables are the scripts' own: every ``<!-- NAME:begin -->`` block is named after a
    ``benchmarks/`` script (``NAME`` or ``NAME_PART``) that writes it with ``markdown_block``, and a filled block
    quotes that script's command; no dated measurement sits outside a block."""
    page = (DOCS / "benchmarks.md").read_text()
    names = re.findall(r"^<!-- ([\w-]+):begin -->$", page, flags=re.M)
    assert names, "docs/benchmarks.md has no generated block"
    for name in names:
        body = page.split(f"<!-- {name}:begin -->", 1)[1].split(f"<!-- {name}:end -->", 1)[0].strip()
        stems = [s for s in (name, name.rsplit("_", 1)[0]) if (ROOT / "benchmarks" / f"{s}.py").is_file()]
        assert stems, f"block {name!r}: no benchmarks/{name}.py writes it"
        assert "markdown_block" in (ROOT / "benchmarks" / f"{stems[0]}.py").read_text(), name
        if body:
            assert re.search(rf"^Command: `(\w+=\S+ )*python3 benchmarks/{stems[0]}\.py", body, flags=re.M), \
                f"block {name!r} does not quote its script's command"
    outside = re.sub(r"<!-- ([\w-]+):begin -->.*?<!-- \1:end -->", "", page, flags=re.S)
    assert not re.search(r"\b20\d\d-\d\d-\d\d\b", outside), "a dated measurement outside the scripts' blocks"
