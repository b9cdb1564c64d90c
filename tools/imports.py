#!/usr/bin/env python3
"""List the module imports of the workspace's crates and fail on a cycle.

Usage: python3 tools/imports.py [--list]

For each crate (core/src, host-cli/src, wasm/src) every file is a module (`a/b.rs` and
`a/b/mod.rs` are `a::b`). A module depends on another when it names it by a `crate::` path
(in a `use` or inline) or by `super::` / `self::`, resolved to the deepest module the path
reaches. A module with its descendants is one room: a dependency between two modules neither
of which contains the other is one between the two sibling rooms that hold them (`plot::lines
-> profile` is `plot -> profile`), and a parent's dependencies on its own children (it declares
them) do not count.
Exit 1, with the cycle printed, when two modules depend on each other through any chain;
`--list` prints every module's dependencies.
"""

import re
import sys
from pathlib import Path

CRATES = ["core/src", "host-cli/src", "wasm/src"]


def modules(root: Path) -> dict:
    mods = {}
    for f in sorted(root.rglob("*.rs")):
        rel = f.relative_to(root).with_suffix("")
        parts = list(rel.parts)
        if parts[-1] == "mod":
            parts = parts[:-1]
        if parts in (["lib"], ["main"]):
            parts = []
        mods[tuple(parts)] = f
    return mods


def strip(text: str) -> str:
    # comments and string literals name no modules
    text = re.sub(r"//[^\n]*", "", text)
    text = re.sub(r"/\*.*?\*/", "", text, flags=re.S)
    text = re.sub(r'r#*"(?:.|\n)*?"#*', '""', text)
    text = re.sub(r'"(?:\\.|[^"\\])*"', '""', text)
    return text


def expand_use(body: str):
    """The paths of one `use` tree (`a::{b, c::{d, e}}` → a::b, a::c::d, a::c::e)."""
    body = body.strip()
    m = re.match(r"^([\w:]*?)(?:::)?\{(.*)\}$", body, flags=re.S)
    if not m:
        yield re.split(r"\s+as\s+", body)[0].strip()
        return
    prefix, inner = m.group(1), m.group(2)
    depth, cur, items = 0, "", []
    for ch in inner:
        if ch == "{":
            depth += 1
        elif ch == "}":
            depth -= 1
        if ch == "," and depth == 0:
            items.append(cur)
            cur = ""
        else:
            cur += ch
    items.append(cur)
    for it in items:
        it = it.strip()
        if not it:
            continue
        for p in expand_use(it):
            yield f"{prefix}::{p}" if prefix else p


def paths(text: str):
    text = strip(text)
    for m in re.finditer(r"\buse\s+([^;]+);", text):
        yield from expand_use(m.group(1))
    for m in re.finditer(r"\b((?:crate|super|self)(?:::\w+)+)", text):
        yield m.group(1)


def resolve(path: str, here: tuple, mods: dict, is_dir: bool):
    segs = path.split("::")
    if segs[0] == "crate":
        base, rest = (), segs[1:]
    elif segs[0] in ("super", "self"):
        # a file module's `self` is itself and `super` its parent; a `mod.rs`'s likewise
        base = here
        while segs and segs[0] in ("super", "self"):
            if segs[0] == "super":
                base = base[:-1]
            segs = segs[1:]
        rest = segs
    else:
        return None
    best = base
    for k in range(1, len(rest) + 1):
        cand = base + tuple(rest[:k])
        if cand in mods:
            best = cand
        else:
            break
    return best


def related(a: tuple, b: tuple) -> bool:
    n = min(len(a), len(b))
    return a[:n] == b[:n]


def graph(root: Path) -> dict:
    mods = modules(root)
    g = {m: set() for m in mods}
    for m, f in mods.items():
        text = f.read_text()
        for p in paths(text):
            t = resolve(p, m, mods, f.name == "mod.rs")
            if t is not None and t in mods and not related(m, t):
                k = 0
                while m[k] == t[k]:
                    k += 1
                a, b = m[: k + 1], t[: k + 1]
                g.setdefault(a, set()).add(b)
                g.setdefault(b, set())
    return g


def cycles(g: dict):
    """Strongly connected components with more than one module (Tarjan)."""
    index, low, stack, on, out = {}, {}, [], set(), []
    counter = [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in sorted(g[v]):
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
    for v in sorted(g):
        if v not in index:
            visit(v)
    return out


def name(m: tuple) -> str:
    return "::".join(m) or "(crate root)"


def main() -> int:
    ws = Path(__file__).resolve().parent.parent
    bad = 0
    for c in CRATES:
        g = graph(ws / c)
        if "--list" in sys.argv:
            print(f"# {c}")
            for m in sorted(g):
                print(f"{name(m)} -> {', '.join(name(t) for t in sorted(g[m])) or '-'}")
        for comp in cycles(g):
            bad += 1
            print(f"{c}: import cycle between {', '.join(name(m) for m in comp)}")
            for m in comp:
                inner = sorted(t for t in g[m] if t in comp)
                print(f"  {name(m)} -> {', '.join(name(t) for t in inner)}")
    if bad:
        return 1
    print(f"no import cycles in {', '.join(CRATES)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
