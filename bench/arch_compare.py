#!/usr/bin/env python3
"""Compares two output trees of bench/arch_compare.sh file by file.

Every file must be byte-identical, except a JSON file whose only differences lie in keys that measure the
machine (MACHINE_KEYS, at any depth: wall times, rates, thread count, the engine's memory per ball) and a text
file whose only differences are the machine's numbers in MACHINE_TEXT (report.md's total wall time); such a file
is listed with what differed. Prints one line per file that is not identical and a verdict; exits 1
when a file is missing on one side or differs in anything else.
Usage: arch_compare.py OLD_DIR NEW_DIR
"""
import json
import os
import re
import sys

MACHINE_KEYS = {"wall_s", "particle_steps_per_s", "synthesis_s", "spectrum_s", "bytes_per_particle", "threads",
                "condition_wall_s_total"}
MACHINE_TEXT = [re.compile(rb"(Condition wall time in total: )[0-9.e+-]+( s)")]


def masked(text):
    for r in MACHINE_TEXT:
        text = r.sub(rb"\1#\2", text)
    return text


def files_of(root):
    out = set()
    for d, _, names in os.walk(root):
        for n in names:
            out.add(os.path.relpath(os.path.join(d, n), root))
    return out


def differing_keys(a, b, path=""):
    """The dotted keys where a and b differ; None when they differ outside MACHINE_KEYS."""
    if isinstance(a, dict) and isinstance(b, dict):
        keys = []
        for k in sorted(set(a) | set(b)):
            if k not in a or k not in b:
                if k in MACHINE_KEYS:
                    keys.append(path + k)
                    continue
                return None
            if a[k] == b[k]:
                continue
            if k in MACHINE_KEYS:
                keys.append(path + k)
                continue
            sub = differing_keys(a[k], b[k], path + k + ".")
            if sub is None:
                return None
            keys += sub
        return keys
    if isinstance(a, list) and isinstance(b, list) and len(a) == len(b):
        keys = []
        for i, (x, y) in enumerate(zip(a, b)):
            if x != y:
                sub = differing_keys(x, y, f"{path}[{i}].")
                if sub is None:
                    return None
                keys += sub
        return keys
    return None if a != b else []


def main(old, new):
    a, b = files_of(old), files_of(new)
    bad = 0
    for f in sorted(a ^ b):
        print(f"MISSING on the {'new' if f in a else 'old'} side: {f}")
        bad += 1
    identical = timing_only = 0
    for f in sorted(a & b):
        x = open(os.path.join(old, f), "rb").read()
        y = open(os.path.join(new, f), "rb").read()
        if x == y:
            identical += 1
            continue
        keys = None
        if f.endswith(".json"):
            keys = differing_keys(json.loads(x), json.loads(y))
        elif masked(x) == masked(y):
            keys = ["machine numbers in the text"]
        if keys is not None:
            timing_only += 1
            shown = sorted({k.split("].")[-1] for k in keys})
            print(f"timing only: {f} ({len(keys)} values: {', '.join(shown)})")
            continue
        bad += 1
        xl, yl = x.decode(errors="replace").splitlines(), y.decode(errors="replace").splitlines()
        line = next((i for i, (p, q) in enumerate(zip(xl, yl)) if p != q), min(len(xl), len(yl)))
        print(f"DIFFERS: {f} (first at line {line + 1})")
    total = len(a | b)
    print(f"{total} files: {identical} byte-identical, {timing_only} differ only in the machine's numbers ({', '.join(sorted(MACHINE_KEYS))}; "
          f"report.md's total wall time), {bad} differ otherwise or are missing")
    return 1 if bad else 0


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    sys.exit(main(sys.argv[1], sys.argv[2]))
