#!/usr/bin/env python3
"""Compare two result trees (OUT/results of `cargo xtask reproduce`) field by field.

Usage: scripts/compare_results.py OLD_RESULTS NEW_RESULTS

Every JSON file of OLD must exist in NEW, and every field of OLD must hold the same value in NEW,
compared exactly (floats as parsed from their shortest round-trip form, so equal values are equal
bits). Allowed differences, and only these: `wall_seconds` (a measurement), `seed` written as a
decimal string instead of a number (the same integer), and fields that NEW adds and OLD lacks,
which are listed. Exit status 0 when the trees agree, 1 otherwise.
"""

import json
import sys
from pathlib import Path


def compare(old, new, where, problems, added):
    if isinstance(old, dict):
        if not isinstance(new, dict):
            problems.append(f"{where}: an object became {type(new).__name__}")
            return
        for key, value in old.items():
            here = f"{where}.{key}" if where else key
            if key not in new:
                problems.append(f"{here}: missing in the new file")
            elif key == "wall_seconds":
                continue
            elif key == "seed" and isinstance(value, int) and isinstance(new[key], str):
                if str(value) != new[key]:
                    problems.append(f"{here}: {value} became {new[key]!r}")
            else:
                compare(value, new[key], here, problems, added)
        for key in new.keys() - old.keys():
            added.add(f"{where}.{key}".split(".", 1)[-1] if where else key)
    elif isinstance(old, list):
        if not isinstance(new, list) or len(old) != len(new):
            problems.append(f"{where}: a list of {len(old)} changed length or type")
            return
        for i, (a, b) in enumerate(zip(old, new)):
            compare(a, b, f"{where}[{i}]", problems, added)
    elif type(old) is not type(new) or old != new:
        # NaN never occurs: non-finite numbers are written as null.
        problems.append(f"{where}: {old!r} became {new!r}")


def strip_indices(name):
    out, depth = "", 0
    for c in name:
        if c == "[":
            depth += 1
        elif c == "]":
            depth -= 1
        elif depth == 0:
            out += c
    return out


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    old_root, new_root = Path(sys.argv[1]), Path(sys.argv[2])
    old_files = sorted(p.relative_to(old_root) for p in old_root.rglob("*.json"))
    new_files = sorted(p.relative_to(new_root) for p in new_root.rglob("*.json"))
    problems, added, values = [], set(), 0
    for rel in sorted(set(new_files) - set(old_files)):
        problems.append(f"{rel}: only in the new tree")
    for rel in old_files:
        if not (new_root / rel).is_file():
            problems.append(f"{rel}: missing in the new tree")
            continue
        old = json.loads((old_root / rel).read_text())
        new = json.loads((new_root / rel).read_text())
        before = len(problems)
        compare(old, new, "", problems, added)
        problems[before:] = [f"{rel}: {p}" for p in problems[before:]]
        values += sum(1 for _ in walk(old))
    print(f"{len(old_files)} files, {values} values of the old files compared")
    print("fields only in the new files:", ", ".join(sorted({strip_indices(a) for a in added})) or "none")
    if problems:
        print(f"{len(problems)} differences:")
        for p in problems[:50]:
            print("  " + p)
        sys.exit(1)
    print("every old value is unchanged (wall_seconds ignored; seed compared as an integer)")


def walk(value):
    if isinstance(value, dict):
        for v in value.values():
            yield from walk(v)
    elif isinstance(value, list):
        for v in value:
            yield from walk(v)
    else:
        yield value


if __name__ == "__main__":
    main()
