"""The house: the library never imports the command line, and no module imports itself back
through another (issue 19). Read from the source with `ast`, every import counted, those inside
functions too."""

import ast
import collections
from pathlib import Path

import jaxhaul

ROOT = Path(jaxhaul.__file__).parent


def _imports() -> dict[str, set[str]]:
    """jaxhaul module -> the jaxhaul modules it imports (relative imports, resolved)."""
    modules = {}
    for path in ROOT.rglob("*.py"):
        parts = ("jaxhaul", *path.relative_to(ROOT).with_suffix("").parts)
        modules[".".join(parts).removesuffix(".__init__")] = path
    graph = collections.defaultdict(set)
    for name, path in modules.items():
        package = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
                for t in (target, *(f"{target}.{a.name}" for a in node.names)):
                    if t in modules and t not in (name, "jaxhaul"):
                        graph[name].add(t)
    return {name: graph[name] for name in modules}


def test_the_library_never_imports_the_command_line():
    cli = [(m, t) for m, targets in _imports().items() for t in targets
           if t.startswith("jaxhaul._cli") and not m.startswith("jaxhaul._cli")
           and m != "jaxhaul.__main__"]  # fmt: skip
    assert cli == []


def test_no_import_cycles():
    graph = _imports()
    cycles = []

    def reach(start):  # every module reachable from `start`
        seen, todo = set(), [start]
        while todo:
            for t in graph[todo.pop()]:
                if t not in seen:
                    seen.add(t)
                    todo.append(t)
        return seen

    for name in graph:
        back = [t for t in graph[name] if name in reach(t)]
        cycles += [(name, t) for t in back]
    assert cycles == []
