"""The tables of VALIDATION.md and BENCHMARKS.md: each is either written by the script that owns
it, or marked with the command and commit it was measured at.

    python validation/doctables.py --check [NAME ...] [--refdata ../shared/refdata]
    python validation/doctables.py --write NAME [NAME ...] [--refdata ../shared/refdata]

A regenerated table sits between marker comments in its document::

    <!-- table: reference_baseline -->

    | case | channel | ... |
    |---|---|...|
    ...

    <!-- /table -->

and ``--check`` runs its script and compares cell by cell, numbers to the printed precision (a
difference of one unit in the last printed digit is a rounding flip, not a change); ``--write``
replaces the document's table by the script's. A table that sampling or machine timings made
(calibration coverage, accuracy, surrogate scores, benchmarks) cannot be regenerated in CI; the
line above it says so::

    Measured with `COMMAND` at commit `abc1234` (...).

The commit is the one whose code produced the numbers: when rerunning, name the commit the
tree was at (``git rev-parse --short HEAD``, with no uncommitted changes); the tables written
before this check name the commit that recorded them, which held that code. ``problems``
finds every table in both documents that is neither, and ``commits_exist`` that each named
commit is in the history (tests/test_documents.py runs all three checks).
"""

from __future__ import annotations

import argparse
import re
import subprocess
import sys
import tempfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DOCUMENTS = ("VALIDATION.md", "BENCHMARKS.md")
REFDATA = ROOT.parent / "shared" / "refdata"

_START = re.compile(r"^<!-- table: (?P<name>[a-z0-9_]+) -->\s*$")
_END = re.compile(r"^<!-- /table -->\s*$")
MEASURED = re.compile(r"^Measured with `(?P<command>[^`]+)` at commit `(?P<commit>[0-9a-f]{7,40})`")
_RULE = re.compile(r"^\|(\s*:?-{3,}:?\s*\|)+\s*$")
_NUMBER = re.compile(r"[+-]?\d+(?:\.(\d+))?")


def _paper(refdata):
    from ubet.paper import comparison_markdown, run_paper

    with tempfile.TemporaryDirectory() as out:
        return comparison_markdown(run_paper(out, figures=False))


def _script(name):
    """A script of this folder as a module (they import each other by file name)."""
    import importlib

    here = str(Path(__file__).resolve().parent)
    if here not in sys.path:
        sys.path.insert(0, here)
    return importlib.import_module(name)


def _baseline(refdata):
    return _script("reference_baseline").table(refdata)


def _lstsq(refdata):
    return _script("term_library_lstsq").table(refdata)


def _spline(refdata):
    return _script("spline_lstsq").table(refdata)


def _spline_means(refdata):
    return _script("spline_lstsq").means_table(refdata)


@dataclass(frozen=True)
class Table:
    """A document table and the script that writes it."""

    document: str
    command: str
    build: Callable[[Path], str]  # refdata folder -> the Markdown table
    refdata: bool  # needs ../shared/refdata
    slow: bool = False  # a minute or more: a slow test


TABLES = {
    "paper_comparison": Table(
        "VALIDATION.md", "ubet paper --out paper_out --overwrite", _paper, refdata=False
    ),
    "reference_baseline": Table(
        "VALIDATION.md",
        "python validation/reference_baseline.py --overwrite",
        _baseline,
        refdata=True,
    ),
    "term_library_lstsq": Table(
        "VALIDATION.md", "python validation/term_library_lstsq.py", _lstsq, refdata=True, slow=True
    ),
    "spline_lstsq": Table(
        "VALIDATION.md", "python validation/spline_lstsq.py", _spline, refdata=True
    ),
    "spline_lstsq_means": Table(
        "VALIDATION.md", "python validation/spline_lstsq.py", _spline_means, refdata=True
    ),
}


@dataclass
class DocTable:
    """One Markdown table of a document: where it is and how it is marked."""

    document: str
    line: int  # 1-based line of its header row
    text: str
    generated: str | None  # the marker's name
    command: str | None  # of a measured table
    commit: str | None


def tables(document: str, text: str) -> list[DocTable]:
    """Every Markdown table of ``text`` (outside code fences), with its marking."""
    lines = text.splitlines()
    found, inside, fence, i = [], None, False, 0
    while i < len(lines):
        line = lines[i]
        if line.startswith("```"):
            fence = not fence
        elif not fence and (m := _START.match(line)):
            inside = m["name"]
        elif not fence and _END.match(line):
            inside = None
        elif (
            not fence and line.startswith("|") and i + 1 < len(lines) and _RULE.match(lines[i + 1])
        ):
            j = i
            while j < len(lines) and lines[j].startswith("|"):
                j += 1
            above = next((s for s in reversed(lines[:i]) if s.strip()), "")
            m = MEASURED.match(above)
            found.append(
                DocTable(
                    document,
                    i + 1,
                    "\n".join(lines[i:j]),
                    inside,
                    m["command"] if m else None,
                    m["commit"] if m else None,
                )
            )
            i = j
            continue
        i += 1
    return found


def problems(root: Path = ROOT) -> list[str]:
    """Tables that are neither regenerated nor marked as measured, markers that name no known
    table or a table of another document, blocks that are not closed or hold other than one
    table, and regenerated tables missing from their document."""
    out = []
    for doc in DOCUMENTS:
        text = (root / doc).read_text()
        starts = [m["name"] for m in map(_START.match, text.splitlines()) if m]
        if len(starts) != sum(1 for s in text.splitlines() if _END.match(s)):
            out.append(f"{doc}: a '<!-- table: NAME -->' block is not closed by '<!-- /table -->'")
        found = tables(doc, text)
        for t in found:
            if t.generated is None and t.commit is None:
                out.append(
                    f"{doc}:{t.line}: table neither regenerated (<!-- table: NAME --> "
                    "block) nor marked 'Measured with `COMMAND` at commit `HASH`'"
                )
            elif t.generated is not None and t.generated not in TABLES:
                out.append(
                    f"{doc}:{t.line}: no script writes table {t.generated!r}; known: "
                    f"{', '.join(TABLES)}"
                )
            elif t.generated is not None and TABLES[t.generated].document != doc:
                out.append(
                    f"{doc}:{t.line}: table {t.generated!r} belongs in "
                    f"{TABLES[t.generated].document}"
                )
        for name in starts:
            if sum(t.generated == name for t in found) != 1:
                out.append(f"{doc}: block {name!r} must hold exactly one table")
    for name, spec in TABLES.items():
        if name not in {
            t.generated for t in tables(spec.document, (root / spec.document).read_text())
        }:
            out.append(f"{spec.document}: table {name!r} (written by {spec.command}) is missing")
    return out


def document_table(name: str, root: Path = ROOT) -> str:
    """The text of regenerated table ``name`` as its document holds it."""
    spec = TABLES[name]
    for t in tables(spec.document, (root / spec.document).read_text()):
        if t.generated == name:
            return t.text
    raise KeyError(f"{spec.document} has no '<!-- table: {name} -->' block")


def _cells(table: str) -> list[list[str]]:
    return [
        [c.strip() for c in row.strip().strip("|").split("|")] for row in table.strip().splitlines()
    ]


def _same_cell(a: str, b: str) -> bool:
    """Equal text, numbers equal to their printed precision: the same digits after the point,
    at most one unit apart in the last (a rounding flip)."""
    if a == b:
        return True
    if _NUMBER.sub("#", a) != _NUMBER.sub("#", b):
        return False
    for x, y in zip(_NUMBER.finditer(a), _NUMBER.finditer(b), strict=True):
        decimals = len(x[1] or "")
        if decimals != len(y[1] or ""):
            return False
        if abs(float(x[0]) - float(y[0])) > 1.5 * 10.0**-decimals:
            return False
    return True


def compare(document: str, regenerated: str) -> list[str]:
    """Cell-by-cell differences between a document's table and the regenerated one
    (empty when it reproduces)."""
    old, new = _cells(document), _cells(regenerated)
    if len(old) != len(new):
        return [f"the document has {len(old)} rows, the script writes {len(new)}"]
    diffs = []
    for i, (ro, rn) in enumerate(zip(old, new, strict=True), start=1):
        if len(ro) != len(rn):
            diffs.append(f"row {i}: the document has {len(ro)} cells, the script {len(rn)}")
            continue
        for j, (a, b) in enumerate(zip(ro, rn, strict=True), start=1):
            if not _same_cell(a, b):
                diffs.append(
                    f"row {i} ({ro[0] or rn[0]!s}), column {j} ({old[0][j - 1]}): "
                    f"document {a!r}, script {b!r}"
                )
    return diffs


def check(name: str, refdata: Path = REFDATA, root: Path = ROOT) -> list[str]:
    """Regenerate table ``name`` and compare it with its document."""
    return compare(document_table(name, root), TABLES[name].build(Path(refdata)))


def write(name: str, refdata: Path = REFDATA, root: Path = ROOT) -> bool:
    """Replace table ``name`` in its document by the script's. Returns whether it changed."""
    spec = TABLES[name]
    path = root / spec.document
    text = path.read_text()
    old = document_table(name, root)
    new = spec.build(Path(refdata)).strip()
    if old == new:
        return False
    if text.count(old) != 1:
        raise SystemExit(f"{spec.document}: the text of table {name!r} occurs more than once")
    path.write_text(text.replace(old, new))
    return True


def commits_exist(root: Path = ROOT) -> list[str] | None:
    """Measured tables whose commit is not in this repository's history; None where the history
    cannot tell (no git, or a shallow clone)."""

    def git(*args):
        return subprocess.run(["git", "-C", str(root), *args], capture_output=True, text=True)

    try:
        shallow = git("rev-parse", "--is-shallow-repository")
    except OSError:
        return None
    if shallow.returncode != 0 or shallow.stdout.strip() != "false":
        return None
    missing = []
    for doc in DOCUMENTS:
        for t in tables(doc, (root / doc).read_text()):
            if t.commit and git("cat-file", "-e", f"{t.commit}^{{commit}}").returncode != 0:
                missing.append(f"{doc}:{t.line}: commit {t.commit} is not in the history")
    return missing


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    mode = parser.add_mutually_exclusive_group(required=True)
    mode.add_argument(
        "--check",
        nargs="*",
        metavar="NAME",
        help="regenerate and compare these tables (default: all)",
    )
    mode.add_argument(
        "--write",
        nargs="+",
        metavar="NAME",
        choices=list(TABLES),
        help="replace these tables in their documents by the scripts' output",
    )
    parser.add_argument("--refdata", default=str(REFDATA))
    args = parser.parse_args(argv)
    if args.write:
        for name in args.write:
            changed = write(name, Path(args.refdata))
            print(f"{name}: {'rewritten' if changed else 'unchanged'} in {TABLES[name].document}")
        return 0
    failed = problems()
    for name in args.check or list(TABLES):
        if name not in TABLES:
            failed.append(f"unknown table {name!r}; known: {', '.join(TABLES)}")
            continue
        if TABLES[name].refdata and not Path(args.refdata).is_dir():
            print(f"{name}: skipped (reference data not found at {args.refdata})")
            continue
        try:
            diffs = check(name, Path(args.refdata))
        except KeyError as err:  # no block in the document: problems() says so
            print(f"{name}: not checked ({err.args[0]})")
            continue
        failed += [f"{name}: {d}" for d in diffs]
        print(f"{name}: {'reproduces' if not diffs else f'{len(diffs)} cells differ'}")
    for line in failed:
        print(line, file=sys.stderr)
    return 1 if failed else 0


if __name__ == "__main__":
    raise SystemExit(main())
