"""The library's layers (``hosekit.LAYERS``): every import of every module, lazy ones included,
goes to its own layer or a layer below, and no chapter imports another, but for the declared
``hosekit.LAYER_EXCEPTIONS``."""

import ast
from pathlib import Path

import hosekit

PACKAGE = Path(hosekit.__file__).resolve().parent
LAYER_OF = {unit: rank for rank, (_, units) in enumerate(hosekit.LAYERS)
            for unit in units}
CHAPTERS = set(dict(hosekit.LAYERS)["chapters"])


def _unit(module: str) -> str:
    """The top-level module or package of ``hosekit.<unit>...`` ('' for the package itself)."""
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else ""


def _imports():
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = path.relative_to(PACKAGE).with_suffix("").parts
        if parts == ("__init__",):
            continue
        importer = parts[0]
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.module and \
                    node.module.split(".")[0] == "hosekit":
                targets = [_unit(node.module)] if node.module != "hosekit" else \
                    [a.name for a in node.names]
            elif isinstance(node, ast.Import):
                targets = [_unit(a.name) for a in node.names
                           if a.name.split(".")[0] == "hosekit"]
            else:
                continue
            for target in targets:
                yield path.relative_to(PACKAGE), importer, target


def test_every_module_has_a_layer():
    units = {p.stem if p.suffix == ".py" else p.name for p in PACKAGE.iterdir()
             if (p.suffix == ".py" and p.stem != "__init__") or (p / "__init__.py").exists()}
    assert units == set(LAYER_OF), units ^ set(LAYER_OF)


def test_imports_follow_the_layers():
    crossings = set()
    for path, importer, target in _imports():
        if target not in LAYER_OF:  # the package itself, or its own names (REPO_ROOT, ...)
            assert target == "" or (not target.startswith("_") and hasattr(hosekit, target)), \
                (path, target)
            continue
        if target == importer:
            continue
        up = LAYER_OF[target] > LAYER_OF[importer]
        sideways = importer in CHAPTERS and target in CHAPTERS
        if up or sideways:
            crossings.add((importer, target))
    assert crossings <= set(hosekit.LAYER_EXCEPTIONS), crossings - set(hosekit.LAYER_EXCEPTIONS)
    # an exception that no longer happens is removed from the list
    assert crossings == set(hosekit.LAYER_EXCEPTIONS)


def test_the_test_sees_a_crossing():
    importers = {(importer, target) for _, importer, target in _imports()}
    assert ("deploy", "geds") in importers and ("ch6", "experiment") in importers


MAX_LINES = 100
"""No function or method, kernel or not, is longer than this (its ``def`` to its last line,
decorators left out, docstring in)."""


def _long_functions():
    for path in sorted(PACKAGE.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef) and \
                    node.end_lineno - node.lineno + 1 > MAX_LINES:
                yield str(path.relative_to(PACKAGE)), node.name


def test_no_function_is_longer_than_a_screen_or_two():
    long = set(_long_functions())
    assert not long, long
