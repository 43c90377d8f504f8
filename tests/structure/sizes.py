#!/usr/bin/env python3
"""The three longest functions outside tests and the three largest source files of a checkout,
by check.py's own function parser (crates/*/src, and tasks/*/src where an older checkout has it).

    python3 tests/structure/sizes.py [ROOT]      # ROOT defaults to this checkout
"""
import glob
import importlib.util
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
spec = importlib.util.spec_from_file_location("check", os.path.join(HERE, "check.py"))
check = importlib.util.module_from_spec(spec)
spec.loader.exec_module(check)

root = sys.argv[1] if len(sys.argv) > 1 else os.path.join(HERE, "..", "..")
files = [
    p
    for parent in ("crates", "tasks")
    for p in glob.glob(os.path.join(root, parent, "*", "src", "**", "*.rs"), recursive=True)
]
functions = []
for path in files:
    src = check.without_tests(check.strip(open(path).read()))
    for name, first, last in check.function_bodies(src):
        functions.append((last - first + 1, f"{os.path.relpath(path, root)}:{first} fn {name}"))
print("longest functions (lines):")
for n, where in sorted(functions, reverse=True)[:3]:
    print(f"  {n:4}  {where}")
print("largest files (lines):")
sizes = sorted(((sum(1 for _ in open(p)), os.path.relpath(p, root)) for p in files), reverse=True)
for n, path in sizes[:3]:
    print(f"  {n:4}  {path}")
