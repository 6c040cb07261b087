"""The import plan as docs/extending.md ("The layers") describes it, read from the source:
module-level imports run down the layers (or within one), with no circle; an import inside a
function is deferred for start-up time (or an optional extra) and says so in a comment; the
one import back up is the documented one."""

from __future__ import annotations

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parent.parent / "pfollow"

LAYERS = {
    "exceptions": 0, "cache": 0, "constants": 0, "schema": 0, "interrupts": 0, "progress": 0,
    "validation": 0, "extras": 0, "rotation": 0, "files": 0, "path": 1, "interface": 2,
    "model": 3, "engines": 4,
    "control": 5, "planning": 6, "simulation": 6, "io": 7, "export": 8, "study": 8, "cli": 9,
    "__main__": 9,
}  # fmt: skip
"""Each top-level module or subpackage of pfollow, by its floor (docs/extending.md)."""

BACK_UP = {("pfollow.model.parametrization.base", "pfollow.engines.evaluators")}
"""The imports that run back up, each explained in docs/extending.md (deferred)."""


def _modules() -> dict[str, Path]:
    out = {}
    for path in PACKAGE.rglob("*.py"):
        parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


MODULES = _modules()


def _targets(module: str, node: ast.Import | ast.ImportFrom, package: bool) -> list[str]:
    """The pfollow modules an import statement loads."""
    if isinstance(node, ast.Import):
        names = [a.name for a in node.names]
    else:
        base = node.module or ""
        if node.level:
            parts = module.split(".") if package else module.split(".")[:-1]
            parts = parts[: len(parts) - (node.level - 1)]
            base = ".".join(parts + ([base] if base else []))
        names = [f"{base}.{a.name}" if f"{base}.{a.name}" in MODULES else base for a in node.names]
    return [n for n in names if n.split(".")[0] == "pfollow"]


def _imports():
    """(module, target, deferred) for every import of a pfollow module
    (those under ``if TYPE_CHECKING`` left out), and (module, line, the statement's lines and
    the comment above it) for every import inside a function."""
    found, in_functions = [], []
    for module, path in MODULES.items():
        source = path.read_text()
        lines = source.splitlines()
        tree = ast.parse(source)
        package = path.name == "__init__.py"
        skipped: set[int] = set()
        for node in ast.walk(tree):
            if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
                skipped |= {id(n) for n in ast.walk(node)}
        deferred: set[int] = set()
        for node in ast.walk(tree):
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                for sub in ast.walk(node):
                    if isinstance(sub, ast.Import | ast.ImportFrom):
                        deferred.add(id(sub))
                        first = sub.lineno - 1  # and the comment lines right above it
                        while first > 0 and lines[first - 1].strip().startswith("#"):
                            first -= 1
                        text = lines[first : sub.end_lineno]
                        in_functions.append((module, sub.lineno, text))
        for node in ast.walk(tree):
            if isinstance(node, ast.Import | ast.ImportFrom) and id(node) not in skipped:
                for target in _targets(module, node, package):
                    found.append((module, target, id(node) in deferred))
    return found, in_functions


IMPORTS, IN_FUNCTIONS = _imports()


def _floor(module: str) -> int:
    name = module.split(".")[1] if "." in module else "__init__"
    return LAYERS.get(name, -1)


def test_every_module_has_a_floor():
    assert {m for m in MODULES if _floor(m) < 0} <= {"pfollow"}


def test_every_deferred_import_says_why():
    silent = [
        f"{module}:{line}"
        for module, line, text in IN_FUNCTIONS
        if not any("# deferred" in t for t in text)
    ]
    assert not silent, f"imports inside functions without a '# deferred, ...' comment: {silent}"


def test_imports_run_down_the_layers_but_the_documented_one():
    up = {
        (module, target)
        for module, target, _ in IMPORTS
        if target != "pfollow" and _floor(target) > _floor(module)
    }
    assert up == BACK_UP
    deferred = {(m, t) for m, t, d in IMPORTS if d}
    assert deferred >= BACK_UP


def _circle(graph: dict[str, set[str]]) -> list[str] | None:
    """A circle of the directed graph, as the path that closes it, or None."""
    state: dict[str, int] = {}

    def visit(node, trail):
        state[node] = 1
        for nxt in sorted(graph.get(node, ())):
            if state.get(nxt) == 1:
                return [*trail[trail.index(nxt) :], nxt]
            if nxt not in state and (found := visit(nxt, [*trail, nxt])):
                return found
        state[node] = 2
        return None

    for node in sorted(graph):
        if node not in state and (found := visit(node, [node])):
            return found
    return None


def test_no_circle_at_module_level():
    graph: dict[str, set[str]] = {m: set() for m in MODULES}
    for module, target, deferred in IMPORTS:
        if not deferred and target in graph and target != module:
            graph[module].add(target)
            parts = target.split(".")  # importing a.b.c runs a.b first (if not running)
            outer = {".".join(module.split(".")[:k]) for k in range(1, module.count(".") + 2)}
            graph[module] |= {".".join(parts[:k]) for k in range(2, len(parts))} - outer
    assert _circle(graph) is None


def test_the_circle_check_finds_one():
    assert _circle({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": set()}) == ["a", "b", "c", "a"]
    assert _circle({"a": {"b"}, "b": set()}) is None
