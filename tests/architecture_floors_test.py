#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""The floor table of docs/architecture.md against the build.

usage: architecture_floors_test.py docs/architecture.md <build>/csipos-floors.txt

Every line of the documented block ("floor  uses ...") must name exactly the csipos floors that
the module or executable links directly (public and private), as CMake wrote them to
csipos-floors.txt; every module and executable the build has must have its line. Names in
parentheses and after two spaces of the executables' note are prose, not floors.
"""
import re
import sys


def documented(doc_path):
    text = open(doc_path, encoding="utf-8").read()
    block = re.search(r"```\nfloor +uses[^\n]*\n(.*?)```", text, re.S)
    if not block:
        sys.exit(f"{doc_path}: no floor table (a ``` block whose first line starts with 'floor  uses')")
    table = {}
    for line in block.group(1).splitlines():
        if not line.strip():
            continue
        name, _, rest = line.strip().partition(" ")
        uses = re.split(r"\s{2,}|\(", rest.strip())[0].strip()
        table[name] = set() if uses in ("", "-") else {u.strip() for u in uses.split(",")}
    return table


def built(floors_path):
    links, left_out = {}, set()
    for line in open(floors_path, encoding="utf-8"):
        name, _, libs = line.rstrip("\n").partition(": ")
        if name == "not built":  # e.g. the LibTorch floors of a build without it
            left_out.update(libs.split(";"))
            continue
        links[name] = [lib.split("::", 1)[1] for lib in libs.split(";") if lib.startswith("csipos::")]
    # Floors only: csipos::hdf5 and the like are link helpers, not floors.
    return {name: {lib for lib in libs if lib in links or lib in left_out} for name, libs in links.items()}, left_out


def main():
    doc_path, floors_path = sys.argv[1], sys.argv[2]
    doc = documented(doc_path)
    build, left_out = built(floors_path)
    problems = []
    for name, uses in sorted(build.items()):
        if name not in doc:
            problems.append(f"'{name}' is built but has no line in the floor table")
        elif doc[name] != uses:
            problems.append(f"'{name}': the table says it uses {', '.join(sorted(doc[name])) or 'no floor'}; "
                            f"the build links {', '.join(sorted(uses)) or 'no floor'}")
    for name in sorted(set(doc) - set(build) - left_out):
        problems.append(f"'{name}' is in the floor table but not built")
    for p in problems:
        print(f"{doc_path}: {p}")
    if not problems:
        print(f"the floor table of {doc_path} matches the build ({len(build)} modules and executables)")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
