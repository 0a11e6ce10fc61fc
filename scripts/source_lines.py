#!/usr/bin/env python3
"""Count the Rust source lines outside tests, per crate, at one or more git revisions.

Usage: scripts/source_lines.py [REV ...]   (default: HEAD)

A source file is a `.rs` file under `crates/*/src` or `xtask/src`; tests, benches, examples and
the fuzz targets are not source. A file's lines stop at its trailing test module (a line
`#[cfg(test)]` followed by `mod ...`). Two counts per crate: every line, and code lines (not
blank, not a comment, doc comments included among comments). Files over 700 lines are listed.
With several revisions, one column pair per revision and the change from the first to the last.
"""

import re
import subprocess
import sys
from collections import Counter
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
LIMIT = 700
NOT_SOURCE = {"tests", "benches", "examples", "fuzz"}


def git(*args):
    return subprocess.run(
        ["git", *args], cwd=ROOT, capture_output=True, text=True, check=True
    ).stdout


def crate_of(path):
    """The crate a source file belongs to, or None if it is not source."""
    parts = path.split("/")
    if not path.endswith(".rs") or NOT_SOURCE.intersection(parts):
        return None
    if parts[0] == "crates" and len(parts) > 3 and parts[2] == "src":
        return parts[1]
    if parts[0] == "xtask" and parts[1] == "src":
        return "xtask"
    return None


def source_part(text):
    """The lines of a file before its trailing test module."""
    lines = text.split("\n")
    for i, line in enumerate(lines[:-1]):
        if line.strip() == "#[cfg(test)]" and re.match(r"\s*(pub(\(crate\))? )?mod ", lines[i + 1]):
            return lines[:i]
    return lines


def count(rev):
    total, code, long_files = Counter(), Counter(), []
    for path in git("ls-tree", "-r", "--name-only", rev).split("\n"):
        crate = crate_of(path)
        if crate is None:
            continue
        lines = source_part(git("show", f"{rev}:{path}"))
        if lines and lines[-1] == "":
            lines = lines[:-1]
        total[crate] += len(lines)
        code[crate] += sum(1 for l in lines if l.strip() and not l.strip().startswith("//"))
        if len(lines) > LIMIT:
            long_files.append((path, len(lines)))
    return total, code, long_files


def main():
    revs = sys.argv[1:] or ["HEAD"]
    counts = [count(rev) for rev in revs]
    crates = sorted(set().union(*(c[0].keys() for c in counts)))
    head = f"{'crate':14}" + "".join(f"{rev[:12]:>14} {'code':>7}" for rev in revs)
    if len(revs) > 1:
        head += f"{'change':>9}"
    print(head)
    for crate in crates + ["total"]:
        row = f"{crate:14}"
        for total, code, _ in counts:
            t = sum(total.values()) if crate == "total" else total[crate]
            c = sum(code.values()) if crate == "total" else code[crate]
            row += f"{t:>14} {c:>7}"
        if len(revs) > 1:
            first, last = counts[0][1], counts[-1][1]
            a = sum(first.values()) if crate == "total" else first[crate]
            b = sum(last.values()) if crate == "total" else last[crate]
            row += f"{b - a:>+9}"
        print(row)
    for rev, (_, _, long_files) in zip(revs, counts):
        for path, n in long_files:
            print(f"{rev[:12]}: {path} has {n} lines (over {LIMIT})")


if __name__ == "__main__":
    main()
