#!/usr/bin/env python3
"""Clang's thread-safety analysis over the files that use ABSL_GUARDED_BY.

  check-thread-safety.py BUILD_DIR FILE...

Compiles each FILE (relative to the source tree) with the flags CMake
recorded in BUILD_DIR/compile_commands.json, under clang++-14
-fsyntax-only -Wthread-safety -Werror=thread-safety. g++, which builds
diamesh, ignores the annotations; this is what checks them. Exits 77
(ctest's skip code) when clang++-14 is not installed, 1 on any finding.
"""
import json
import os
import shlex
import shutil
import subprocess
import sys


def main():
    build, files = sys.argv[1], sys.argv[2:]
    clang = shutil.which("clang++-14")
    if clang is None:
        print("SKIPPED: clang++-14 is not installed (Debian clang-14)")
        return 77
    with open(os.path.join(build, "compile_commands.json")) as f:
        commands = {os.path.realpath(e["file"]): e for e in json.load(f)}
    failed = False
    for name in files:
        path = os.path.realpath(name)
        entry = commands.get(path)
        if entry is None:
            print(f"{name}: not in compile_commands.json")
            failed = True
            continue
        args = shlex.split(entry["command"])
        out = [clang]
        skip = False
        for a in args[1:]:
            if skip:
                skip = False
            elif a == "-o":
                skip = True
            elif a != "-c":
                out.append(a)
        out += ["-fsyntax-only", "-Wthread-safety", "-Werror=thread-safety",
                "-Wno-unknown-warning-option"]
        r = subprocess.run(out, cwd=entry["directory"], capture_output=True, text=True)
        findings = [l for l in r.stderr.splitlines() if "thread-safety" in l]
        if r.returncode != 0 or findings:
            print(f"{name}: FAIL")
            print(r.stderr)
            failed = True
        else:
            print(f"{name}: no findings")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
