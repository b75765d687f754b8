#!/usr/bin/env python3
"""Report import cycles between the top-level modules of a crate's src/.

Every `crate::NAME` path in a file (in `use` lines and inline paths) is an edge from the
file's top-level module (its first path component under src/) to NAME. Test code (from the
first `#[cfg(test)]` of a file on, and files named tests.rs) is left out unless `--tests`.
Prints the edges and every strongly connected component with more than one module; exits 1
if any. Usage: notes/module-cycles.py [--tests] [core/src]
"""
import os, re, sys
from collections import defaultdict

args = [a for a in sys.argv[1:] if a != "--tests"]
with_tests = "--tests" in sys.argv[1:]
src = args[0] if args else "core/src"
edges = defaultdict(set)
mods = set()
for root, _, files in os.walk(src):
    for f in files:
        if not f.endswith(".rs") or (f == "tests.rs" and not with_tests):
            continue
        rel = os.path.relpath(os.path.join(root, f), src)
        top = rel.split(os.sep)[0].removesuffix(".rs")
        if top in ("lib", "main"):
            continue
        mods.add(top)
        text = open(os.path.join(root, f)).read()
        if not with_tests and "#[cfg(test)]" in text:
            text = text[: text.index("#[cfg(test)]")]
        text = re.sub(r"//[^\n]*", "", text)  # comments (doc links are not imports)
        for m in re.finditer(r"\bcrate::(\w+)", text):
            if m.group(1) != top:
                edges[top].add(m.group(1))
        # grouped imports: use crate::{a, b::c}
        for g in re.finditer(r"\bcrate::\{([^}]*)\}", text):
            for name in re.findall(r"(?:^|,)\s*(\w+)", g.group(1)):
                if name != top:
                    edges[top].add(name)

# Tarjan's strongly connected components
index, low, stack, on, sccs, n = {}, {}, [], set(), [], [0]
def visit(v):
    index[v] = low[v] = n[0]; n[0] += 1
    stack.append(v); on.add(v)
    for w in sorted(edges[v]):
        if w not in index:
            visit(w); low[v] = min(low[v], low[w])
        elif w in on:
            low[v] = min(low[v], index[w])
    if low[v] == index[v]:
        c = []
        while True:
            w = stack.pop(); on.discard(w); c.append(w)
            if w == v:
                break
        sccs.append(sorted(c))
for v in sorted(mods):
    if v not in index:
        visit(v)
for v in sorted(mods):
    print(f"{v} -> {', '.join(sorted(edges[v])) or '-'}")
cycles = [c for c in sccs if len(c) > 1]
for c in cycles:
    print("CYCLE:", " <-> ".join(c))
print("no cycles" if not cycles else f"{len(cycles)} cycle(s)")
sys.exit(1 if cycles else 0)
