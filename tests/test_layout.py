"""The crates' module graph: no two files import each other, and no longer cycle (issue 17).

A file's imports are the module files its paths name: ``crate::a::b``, ``super::x``,
``self::y``, groups ``crate::a::{b, c}``, globs ``use super::*``, and in a ``mod.rs`` /
``lib.rs`` the children it re-exports (``pub use child::Item``). A path resolves to the longest
prefix that is a module file (``crate::cut::Params`` is ``cut/mod.rs``, ``crate::cut::snap::X``
is ``cut/snap.rs``). Comments and ``#[cfg(test)] mod tests`` are left out.

Checked against the tree before the change: it finds the four pairs the issue named
(``mesh``/``repair``, ``cut``/``segmenter``, ``field``/``onering``, the viewer's
``state``/``worker``) and the viewer's ``mod.rs`` with its glob-importing children.
"""
import pathlib
import re

import pytest

from conftest import REPO_DIR

CRATES = ["harmseg", "harmseg-viewer", "harmseg-py", "harmseg-cli"]


def module_files(src: pathlib.Path) -> dict:
    out = {}
    for p in src.rglob("*.rs"):
        rel = list(p.relative_to(src).with_suffix("").parts)
        if rel[-1] == "mod":
            rel = rel[:-1]
        if rel in (["lib"], ["main"]):
            rel = []
        out[tuple(rel)] = p
    return out


def resolve(mods: dict, segs: list):
    for k in range(len(segs), 0, -1):
        if tuple(segs[:k]) in mods:
            return tuple(segs[:k])
    return None


def import_graph(src: pathlib.Path) -> dict:
    mods = module_files(src)
    graph = {m: set() for m in mods}
    for m, path in mods.items():
        code = "\n".join(line.split("//")[0] for line in path.read_text().split("\n"))
        code = re.sub(r"#\[cfg\(test\)\]\s*mod tests\s*\{.*", "", code, flags=re.S)
        is_hub = path.name in ("mod.rs", "lib.rs", "main.rs")
        here = list(m) if is_hub else list(m[:-1])  # what `self` names; `super` is one up

        def base(head: str) -> list:
            return [] if head == "crate" else (list(m[:-1]) if head == "super" else here)

        targets = []
        for mt in re.finditer(r"\b(crate|super|self)((?:::\w+)+)", code):
            targets.append(base(mt.group(1)) + mt.group(2).split("::")[1:])
        for mt in re.finditer(r"\b(crate|super|self)::((?:\w+::)*)\{([^}]*)\}", code):
            pre = [x for x in mt.group(2).split("::") if x]
            for item in mt.group(3).split(","):
                item = item.strip().split(" as ")[0]
                if item:
                    targets.append(base(mt.group(1)) + pre + item.split("::"))
        for mt in re.finditer(r"\buse (crate|super)((?:::\w+)*)::\*", code):
            segs = base(mt.group(1)) + [x for x in mt.group(2).split("::") if x]
            targets.append(segs or None)
        if is_hub:
            for mt in re.finditer(r"^\s*(?:pub(?:\(\w+\))? )?use (\w+)::", code, flags=re.M):
                if mt.group(1) not in ("crate", "super", "self", "std"):
                    targets.append(list(m) + [mt.group(1)])
        for segs in targets:
            t = () if segs is None else resolve(mods, segs)
            if t is not None and t != m and t in graph:
                graph[m].add(t)
    return graph


def cycles(graph: dict) -> list:
    found, color, stack = [], {}, []

    def visit(u):
        color[u] = 1
        stack.append(u)
        for v in sorted(graph[u]):
            if color.get(v) == 1:
                found.append(stack[stack.index(v):] + [v])
            elif v not in color:
                visit(v)
        stack.pop()
        color[u] = 2

    for u in sorted(graph):
        if u not in color:
            visit(u)
    return found


def name(m: tuple) -> str:
    return "/".join(m) or "lib"


@pytest.mark.parametrize("crate", CRATES)
def test_no_two_files_import_each_other_and_no_cycle(crate):
    graph = import_graph(REPO_DIR / "crates" / crate / "src")
    assert graph, f"{crate}: no module files found"
    pairs = sorted(f"{name(a)} <-> {name(b)}" for a in graph for b in graph[a] if a < b and a in graph[b])
    assert not pairs, f"{crate}: files that import each other: {pairs}"
    loops = [" -> ".join(map(name, c)) for c in cycles(graph)]
    assert not loops, f"{crate}: import cycles: {loops}"


def test_the_graph_sees_a_pair_a_glob_and_a_re_export(tmp_path):
    """The checker itself: a pair through `crate::` paths, a glob child of its `mod.rs`, and a
    three-file cycle are all found; a clean tree is clean."""
    src = tmp_path / "src"
    (src / "state").mkdir(parents=True)
    (src / "lib.rs").write_text("pub mod a;\npub mod b;\npub mod c;\npub mod state;\n")
    (src / "a.rs").write_text("use crate::b::Thing;\n")
    (src / "b.rs").write_text("pub struct Thing;\nfn f() { crate::a::g(); }\n")
    (src / "c.rs").write_text("// use crate::a::X; is a comment\n")
    (src / "state" / "mod.rs").write_text("mod jobs;\npub use jobs::Ticket;\n")
    (src / "state" / "jobs.rs").write_text("use super::*;\npub struct Ticket;\n")
    g = import_graph(src)
    assert g[("a",)] == {("b",)} and ("a",) in g[("b",)]
    assert g[("c",)] == set()
    assert g[("state",)] == {("state", "jobs")} and g[("state", "jobs")] == {("state",)}
    assert len(cycles(g)) == 2
    (src / "b.rs").write_text("pub struct Thing;\n")
    (src / "state" / "jobs.rs").write_text("pub struct Ticket;\n")
    assert cycles(import_graph(src)) == []
