"""The package's structure: no two fessim modules import each other (issue 14)."""

import ast
from pathlib import Path

SOURCE = Path(__file__).resolve().parents[1] / "src"


def imports_by_module() -> dict[str, set[str]]:
    """Every fessim module and the fessim modules it imports, at the top or inside a function."""
    modules = {}
    for path in SOURCE.rglob("*.py"):
        name = ".".join(path.relative_to(SOURCE).with_suffix("").parts).removesuffix(".__init__")
        modules[name] = path
    imported = {}
    for name, path in modules.items():
        found = set()
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("fessim"):
                found |= {node.module} | {f"{node.module}.{alias.name}" for alias in node.names}
            elif isinstance(node, ast.Import):
                found |= {alias.name for alias in node.names if alias.name.startswith("fessim")}
        imported[name] = found & set(modules) - {name}
    return imported


def test_no_two_modules_import_each_other():
    imported = imports_by_module()
    assert len(imported) > 50 and "fessim.loop" in imported["fessim.cli"]  # the walk sees the package
    pairs = sorted((a, b) for a, deps in imported.items() for b in deps if a < b and a in imported[b])
    assert pairs == []
