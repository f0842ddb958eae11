"""The package's layers import one way: config -> core -> sim -> envs, viz -> sweep -> study -> cli
(the field study runs on the sweep machinery; the learning environments build on runs alone).

Every import counts, the ones inside functions too (they are how the command line stays fast,
not a way around the layering). ``core.builtin`` is loaded by name from ``config`` (a plug-in)."""

import ast
from pathlib import Path

import quadpayload

PACKAGE = Path(quadpayload.__file__).parent

# each layer and the layers it may import (besides itself)
ALLOWED = {
    "config": set(),
    "core": {"config"},
    "sim": {"config", "core"},
    "envs": {"config", "core", "sim"},
    "viz": {"config", "core", "sim"},
    "study": {"config", "core", "sim", "envs", "viz", "sweep"},
    "sweep": {"config", "core", "sim", "viz"},
    "cli": {"config", "core", "sim", "envs", "viz", "study", "sweep"},
}


def _layer(module: str) -> str | None:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 and parts[0] == "quadpayload" else None


def _imports(path: Path):
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom):
            assert node.level == 0, f"{path}: relative import (imports are absolute here)"
            yield node.lineno, node.module
            if node.module == "quadpayload":
                for alias in node.names:
                    yield node.lineno, f"quadpayload.{alias.name}"
        elif isinstance(node, ast.Import):
            for alias in node.names:
                yield node.lineno, alias.name


def test_every_module_belongs_to_a_layer():
    loose = [p.name for p in PACKAGE.glob("*.py") if p.name not in {"__init__.py", "__main__.py"}]
    assert loose == []


def test_imports_run_one_way():
    wrong = []
    for path in PACKAGE.rglob("*.py"):
        own = path.relative_to(PACKAGE).parts[0]
        if own not in ALLOWED:
            continue
        for line, module in _imports(path):
            target = _layer(module)
            if target is not None and target != own and target not in ALLOWED[own]:
                wrong.append(f"{path.relative_to(PACKAGE)}:{line} imports {module}")
    assert wrong == []


def test_each_package_says_what_it_is_for():
    for layer in ALLOWED:
        doc = ast.get_docstring(ast.parse((PACKAGE / layer / "__init__.py").read_text()))
        assert doc and 1 <= len(doc.strip().splitlines()) <= 3, layer
