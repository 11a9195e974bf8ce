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
           and m not in ("jaxhaul.__main__", "jaxhaul.cli")]  # the command's own entry points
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


# scipy's stats and optimize cost ~0.5 s and ~0.4 s to import (measured with
# `python -X importtime`), a quarter of `import jaxhaul` and of every CLI command's start: the
# few functions that use them import them where they run
DEFERRED_IMPORTS = ("scipy.stats", "scipy.optimize")


def _module_level_imports(tree: ast.Module):
    """The modules a module's own statements import (function and class bodies left out)."""
    todo, found = list(tree.body), []
    while todo:
        node = todo.pop()
        if isinstance(node, ast.Import):
            found += [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and not node.level:
            found += [node.module] + [f"{node.module}.{a.name}" for a in node.names]
        elif isinstance(node, (ast.If, ast.Try, ast.With)):
            todo += [n for n in ast.iter_child_nodes(node) if isinstance(n, ast.stmt)]
    return found


def test_slow_imports_wait_for_the_functions_that_need_them():
    eager = [(str(path.relative_to(ROOT)), name) for path in ROOT.rglob("*.py")
             for name in _module_level_imports(ast.parse(path.read_text()))
             if name.startswith(DEFERRED_IMPORTS)]  # fmt: skip
    assert eager == []


PUBLIC_SUBMODULES = ("cli", "config", "described", "fleet", "mechanics", "metrics", "rail")


def test_the_public_api_is_at_most_120_names_with_none_renamed():
    assert len(jaxhaul.__all__) <= 120, len(jaxhaul.__all__)
    assert sorted(dir(jaxhaul)) == sorted(jaxhaul.__all__)
    for module in (jaxhaul, *(getattr(jaxhaul, m) for m in PUBLIC_SUBMODULES)):
        for name in getattr(module, "__all__", [n for n in vars(module) if not n.startswith("_")]):
            obj = getattr(module, name)
            own = getattr(obj, "__name__", None)  # functions and classes know their name
            if own is not None and not isinstance(obj, type(jaxhaul)):
                assert own == name, f"{module.__name__}.{name} is {own} renamed on import"


def test_names_that_moved_still_resolve_with_a_warning_naming_their_new_place():
    import pytest

    for old, (module, new) in jaxhaul._MOVED.items():
        with pytest.warns(DeprecationWarning, match=old):
            obj = getattr(jaxhaul, old)
        if not module.startswith("_"):
            assert obj is getattr(getattr(jaxhaul, module), new)
    with pytest.raises(AttributeError, match="no attribute 'not_a_name'"):
        jaxhaul.not_a_name  # noqa: B018


def test_import_sets_no_process_wide_xla_flag():
    import os
    import subprocess
    import sys

    env = {k: v for k, v in os.environ.items() if k != "XLA_FLAGS"}
    code = "import os, jaxhaul; print(repr(os.environ.get('XLA_FLAGS')))"
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                         check=True)  # fmt: skip
    assert out.stdout.strip() == "None"
