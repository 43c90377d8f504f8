#!/usr/bin/env python3
"""The workspace's structure, read from its sources: what clippy cannot see.

Prints, and exits 1 if any is found unless --report:
- import circles between the files of one crate (`use crate::a::b`, `super::`, `mod` paths);
- crates (crates/*) that import a crate on their own floor or above it (FLOORS below,
  from the Cargo.toml dependency graph; each crate's workspace dependencies are listed);
- functions over LIMIT lines outside tests, comments included (`fn` bodies by bracket matching,
  strings and comments skipped; clippy's `too_many_lines` holds the same limit over code lines),
  after checking itself on a probe file (probe_long_function.rs.txt) whose function it must find;
- type names (struct, enum, trait, type) defined in more than one crate.

    python3 tests/structure/check.py [--report] [--limit 120]
"""
import os
import re
import sys
from collections import defaultdict

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")
# Every workspace crate's folder, all under crates/.
CRATE_DIRS = {
    d: os.path.join(ROOT, "crates", d)
    for d in sorted(os.listdir(os.path.join(ROOT, "crates")))
    if os.path.isdir(os.path.join(ROOT, "crates", d, "src"))
}
# The floors of the layout: a crate may import only crates on floors below its own. A crate not
# named here takes the floor above its highest dependency.
FLOORS = {
    "arm": 0,
    "cep": 0,
    "files": 0,
    "env": 1,  # with its built-in tasks, over arm's kinematics and cep's priors
    "reactive": 2,
    "rl": 2,
    "lifecycle": 3,  # the run lifecycle as a library
    "sweep": 4,  # sweeps, Slurm and reports over it
    "train": 5,  # the binary: thin subcommands
    "python": 6,  # crates/python, the cep_rl Python package over train
}


def strip(src):
    """The source with comments, strings and char literals blanked (lengths kept)."""
    out, i, n = [], 0, len(src)
    while i < n:
        c = src[i]
        if src.startswith("//", i):
            j = src.find("\n", i)
            j = n if j < 0 else j
            out.append(" " * (j - i))
            i = j
        elif src.startswith("/*", i):
            j = src.find("*/", i + 2)
            j = n if j < 0 else j + 2
            out.append(re.sub(r"[^\n]", " ", src[i:j]))
            i = j
        elif c == "r" and re.match(r'r#*"', src[i:]):
            m = re.match(r'r(#*)"', src[i:])
            end = '"' + m.group(1)
            j = src.find(end, i + len(m.group(0)))
            j = n if j < 0 else j + len(end)
            out.append(re.sub(r"[^\n]", " ", src[i:j]))
            i = j
        elif c == '"':
            j = i + 1
            while j < n and src[j] != '"':
                j += 2 if src[j] == "\\" else 1
            out.append(re.sub(r"[^\n]", " ", src[i : j + 1]))
            i = j + 1
        elif c == "'" and re.match(r"'(\\.|[^\\'])'", src[i:]):
            m = re.match(r"'(\\.|[^\\'])'", src[i:])
            out.append(" " * len(m.group(0)))
            i += len(m.group(0))
        else:
            out.append(c)
            i += 1
    return "".join(out)


def without_tests(src):
    """Drops `#[cfg(test)] mod … { … }` blocks."""
    while True:
        m = re.search(r"#\[cfg\(test\)\]\s*mod\s+\w+\s*\{", src)
        if not m:
            return src
        depth, j = 1, m.end()
        while j < len(src) and depth:
            depth += {"{": 1, "}": -1}.get(src[j], 0)
            j += 1
        src = src[: m.start()] + re.sub(r"[^\n]", " ", src[m.start() : j]) + src[j:]


def crate_files(crate):
    base = os.path.join(CRATE_DIRS[crate], "src")
    for dirpath, _, files in os.walk(base):
        for f in files:
            if f.endswith(".rs"):
                path = os.path.join(dirpath, f)
                rel = os.path.relpath(path, base)[:-3].replace(os.sep, "::")
                rel = re.sub(r"(::)?mod$", "", rel)
                yield ("crate" if rel in ("lib", "main", "") else "crate::" + rel), path


def module_of(path_mod, target, known):
    """The longest known module that `target` (a `crate::…` path) names."""
    parts = target.split("::")
    for k in range(len(parts), 0, -1):
        cand = "::".join(parts[:k])
        if cand in known:
            return cand
    return None


def imports(mod, src, known):
    out = set()
    for m in re.finditer(r"\b(crate|super)((?:::\w+)+|::\{)", src):
        head, rest = m.group(1), m.group(2)
        if rest == "::{":
            # `use crate::{a, b::c}`: each item.
            j = src.find("}", m.end())
            items = re.findall(r"(\w+)", src[m.end() : j])
            targets = [f"crate::{x}" for x in items] if head == "crate" else []
        elif head == "super":
            parent = mod.rsplit("::", 1)[0] if "::" in mod else "crate"
            targets = [parent + rest]
        else:
            targets = ["crate" + rest]
        for t in targets:
            dep = module_of(mod, t, known)
            if dep and dep != mod and not mod.startswith(dep + "::") and dep != "crate":
                out.add(dep)
    return out


def cycles(graph):
    """Strongly connected components with more than one node (Tarjan)."""
    index, low, stack, on, out, counter = {}, {}, [], set(), [], [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    sys.setrecursionlimit(10000)
    for v in list(graph):
        if v not in index:
            visit(v)
    return out


def function_bodies(src):
    """(name, first line, last line) of every `fn` with a body in `src` (stripped source).

    The body is the first `{` after the name at bracket depth 0: a signature's `;` inside
    `[f64; 2]` or `(a, b)` does not end it, and a `;` at depth 0 (a trait method without a
    default) means no body."""
    out = []
    for m in re.finditer(r"\bfn\s+(\w+)", src):
        j, depth = m.end(), 0
        while j < len(src):
            c = src[j]
            if c in "([":
                depth += 1
            elif c in ")]":
                depth -= 1
            elif depth == 0 and c in ";{":
                break
            j += 1
        if j >= len(src) or src[j] == ";":
            continue
        depth, j = 1, j + 1
        while j < len(src) and depth:
            depth += {"{": 1, "}": -1}.get(src[j], 0)
            j += 1
        first = src.count("\n", 0, m.start()) + 1
        out.append((m.group(1), first, src.count("\n", 0, j) + 1))
    return out


def long_functions(path, src, limit):
    out = []
    for name, first, last in function_bodies(src):
        if last - first + 1 > limit:
            out.append((last - first + 1, f"{path}:{first} fn {name}"))
    return out


PROBE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "probe_long_function.rs.txt")


def probe_is_caught(limit):
    """The checker's own test: the probe holds one function over `limit` lines whose signature
    has a `;` in an array type, as `fn f(x: [f64; 2])` (the shape a `[^;{]*` regex missed), and a
    body-less trait method before it. It must be found, and only it."""
    src = without_tests(strip(open(PROBE).read()))
    found = long_functions("probe", src, limit)
    return [w.split(" fn ")[1] for _, w in found] == ["over_the_limit"]


def main():
    report = "--report" in sys.argv
    limit = int(sys.argv[sys.argv.index("--limit") + 1]) if "--limit" in sys.argv else 120
    problems = 0
    if not probe_is_caught(limit):
        print(f"the function checker misses {os.path.relpath(PROBE, ROOT)}'s long function")
        problems += 1
    types = defaultdict(set)
    longs = []
    crates = sorted(CRATE_DIRS)
    for crate in crates:
        files = dict(crate_files(crate))
        graph = {}
        for mod, path in files.items():
            src = without_tests(strip(open(path).read()))
            graph[mod] = imports(mod, src, files)
            for m in re.finditer(r"^\s*pub(?:\([^)]*\))?\s+(?:struct|enum|trait|type)\s+(\w+)", src, re.M):
                types[m.group(1)].add(crate)
            longs += long_functions(os.path.relpath(path, ROOT), src, limit)
        for comp in cycles(graph):
            print(f"circle in {crate}: {' <-> '.join(comp)}")
            problems += 1
    deps = {}
    for crate in crates:
        toml = open(os.path.join(CRATE_DIRS[crate], "Cargo.toml")).read()
        section = re.split(r"^\[dependencies\]\s*$", toml, flags=re.M)
        body = re.split(r"^\[", section[1], flags=re.M)[0] if len(section) > 1 else ""
        deps[crate] = sorted(c for c in crates if re.search(rf"^{c}\s*[.=]", body, re.M))
    # A crate the table does not name (a new task's, a user's) stands one floor above the highest
    # crate it depends on, so adding one needs no edit here.
    floors = dict(FLOORS)
    pending = [c for c in crates if c not in floors]
    while pending:
        ready = [c for c in pending if all(d in floors for d in deps[c])]
        if not ready:
            print(f"crates with no floor: {', '.join(pending)}")
            problems += 1
            break
        for c in ready:
            floors[c] = 1 + max((floors[d] for d in deps[c]), default=-1)
            pending.remove(c)
    for crate in crates:
        if crate not in floors:
            continue
        told = "" if crate in FLOORS else ", from its dependencies"
        print(f"{crate} (floor {floors[crate]}{told}) depends on: {', '.join(deps[crate]) or '(no workspace crate)'}")
        for dep in deps[crate]:
            if crate in FLOORS and floors.get(dep, 99) >= FLOORS[crate]:
                print(f"{crate} imports {dep}, which is not on a floor below it")
                problems += 1
    for n, where in sorted(longs, reverse=True):
        print(f"function of {n} lines (limit {limit}): {where}")
        problems += 1
    for name, cs in sorted(types.items()):
        if len(cs) > 1:
            print(f"type `{name}` defined in {', '.join(sorted(cs))}")
            problems += 1
    print(f"{problems} findings")
    return 0 if report or problems == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
