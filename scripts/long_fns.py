#!/usr/bin/env python3
"""Functions longer than a limit (default 150 lines) in the workspace's Rust sources.

    python3 scripts/long_fns.py [LIMIT] [DIR...]

A function runs from its `fn` line to the line that closes its body (braces counted outside
strings, chars and comments; good enough for this code base). Prints `lines path:line name`,
longest first; exit status 1 if any is over the limit."""
import re
import sys
from pathlib import Path

FN = re.compile(r'^\s*(?:pub(?:\([^)]*\))?\s+)?(?:const\s+)?(?:async\s+)?(?:unsafe\s+)?(?:extern\s+"C"\s+)?fn\s+(\w+)')


def strip(line, state):
    """The line's code without strings, chars and comments; `state` carries a block comment."""
    out, i, n = [], 0, len(line)
    while i < n:
        if state["block"]:
            j = line.find("*/", i)
            if j < 0:
                return "".join(out)
            state["block"], i = False, j + 2
            continue
        c = line[i]
        if line.startswith("//", i):
            break
        if line.startswith("/*", i):
            state["block"], i = True, i + 2
            continue
        if c == '"':
            i += 1
            while i < n and line[i] != '"':
                i += 2 if line[i] == "\\" else 1
            i += 1
            continue
        if c == "'" and re.match(r"'(\\.|[^\\'])'", line[i:]):
            i += len(re.match(r"'(\\.|[^\\'])'", line[i:]).group(0))
            continue
        out.append(c)
        i += 1
    return "".join(out)


def functions(path):
    lines = path.read_text().split("\n")
    state = {"block": False}
    code = [strip(l, state) for l in lines]
    for i, l in enumerate(lines):
        m = FN.match(code[i])
        if not m:
            continue
        depth, opened = 0, False
        for j in range(i, len(code)):
            if not opened and ";" in code[j] and "{" not in code[j]:
                break  # a declaration without a body
            depth += code[j].count("{") - code[j].count("}")
            opened = opened or "{" in code[j]
            if opened and depth <= 0:
                yield j - i + 1, i + 1, m.group(1)
                break


def main():
    args = sys.argv[1:]
    limit = int(args.pop(0)) if args and args[0].isdigit() else 150
    roots = [Path(a) for a in args] or [Path("crates"), Path("src"), Path("tests")]
    long = []
    for root in roots:
        for p in sorted(root.rglob("*.rs")):
            long += [(n, f"{p}:{line}", name) for n, line, name in functions(p) if n > limit]
    for n, where, name in sorted(long, reverse=True):
        print(f"{n:5} {where} {name}")
    return 1 if long else 0


if __name__ == "__main__":
    sys.exit(main())
