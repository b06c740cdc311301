"""Import cycles between the top-level modules of a crate: which `crate::x` paths each
module's files name, and the strongly connected groups of that graph.

    python3 tools/module-cycles.py engine/engine/src [engine/pipeline/src ...]

Prints, per crate, each module's imports and every cycle (a group of modules that reach
each other); "no cycle" when the graph is acyclic. Only `crate::` paths count (`super::`
stays inside a module); re-exports in lib.rs are not an edge.
"""
import os
import re
import sys

PATH = re.compile(r"\bcrate::([a-z_][a-z0-9_]*)")


def top_module(root, path):
    rel = os.path.relpath(path, root)
    first = rel.split(os.sep)[0]
    return first[:-3] if first.endswith(".rs") else first


def reexports(root):
    """Names that lib.rs re-exports at the crate root, by the module they come from."""
    out = {}
    lib = os.path.join(root, "lib.rs")
    if not os.path.exists(lib):
        return out
    text = open(lib, encoding="utf-8").read()
    for m, body in re.findall(r"pub use ([a-z_][a-z0-9_]*)::\{([^}]*)\}", text):
        for name in re.findall(r"[A-Za-z_][A-Za-z0-9_]*", body):
            out[name] = m
    for m, name in re.findall(r"pub use ([a-z_][a-z0-9_]*)::([A-Za-z_][A-Za-z0-9_]*);", text):
        out[name] = m
    return out


USES = re.compile(r"\buse crate::\{([^;]*)\};", re.S)
ROOT_ITEM = re.compile(r"\bcrate::([A-Z][A-Za-z0-9_]*)")


def graph(root):
    names_of = reexports(root)
    mods = {}
    for dirpath, _, files in os.walk(root):
        for f in files:
            if not f.endswith(".rs"):
                continue
            path = os.path.join(dirpath, f)
            m = top_module(root, path)
            if m in ("lib", "main"):
                continue
            text = open(path, encoding="utf-8").read()
            # Doc comments and comments name paths without importing them.
            code = "\n".join(l.split("//")[0] for l in text.splitlines())
            deps = {d for d in PATH.findall(code)}
            # Items named through the crate root: `crate::Film`, `use crate::{Film, x::Y}`.
            for item in ROOT_ITEM.findall(code):
                if item in names_of:
                    deps.add(names_of[item])
            for body in USES.findall(code):
                for part in body.split(","):
                    part = part.strip()
                    head = part.split("::")[0].strip()
                    if head in names_of:
                        deps.add(names_of[head])
                    elif head and head[0].islower():
                        deps.add(head)
            mods.setdefault(m, set()).update(deps)
    names = set(mods)
    return {m: sorted(d & names - {m}) for m, d in mods.items()}


def cycles(g):
    index, low, stack, on, out = {}, {}, [], set(), []
    counter = [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in g.get(v, []):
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

    for v in sorted(g):
        if v not in index:
            visit(v)
    return out


def main():
    failed = False
    for root in sys.argv[1:] or ["engine/engine/src"]:
        g = graph(root)
        print(f"{root}: {len(g)} modules")
        for m in sorted(g):
            print(f"  {m} -> {', '.join(g[m]) or '(none)'}")
        found = cycles(g)
        if found:
            failed = True
            for c in found:
                print(f"  CYCLE: {' <-> '.join(c)}")
        else:
            print("  no cycle")
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
