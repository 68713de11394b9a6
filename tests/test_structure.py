"""The package's structure (issue 22): layers whose imports run one way, no import loop of any length,
few files directly in src/fessim, and no exercise named outside fessim.exercises."""

import ast
import re
from pathlib import Path

import pytest

SOURCE = Path(__file__).resolve().parents[1] / "src"

# The layers, lowest first: a module may import its own layer and those below it, never one above.
LAYERS = ("core", "controllers", "stimulation", "inputs", "analysis", "exercises", "tuning", "config", "store",
          "sim", "envs", "execution", "reporting", "thesis", "cli")
RANK = {layer: rank for rank, layer in enumerate(LAYERS)}


def modules() -> dict[str, Path]:
    found = {}
    for path in SOURCE.rglob("*.py"):
        found[".".join(path.relative_to(SOURCE).with_suffix("").parts).removesuffix(".__init__")] = path
    return found


def imports_by_module() -> dict[str, set[str]]:
    """Every fessim module and the fessim modules it imports, at the top or inside a function."""
    known = modules()
    imported = {}
    for name, path in known.items():
        found = set()
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("fessim"):
                # `from package import submodule` depends on the submodule, not on the package's __init__
                submodules = {f"{node.module}.{alias.name}" for alias in node.names} & set(known)
                names = [alias.name for alias in node.names if f"{node.module}.{alias.name}" not in known]
                found |= submodules | ({node.module} if names else set())
            elif isinstance(node, ast.Import):
                found |= {alias.name for alias in node.names if alias.name.startswith("fessim")}
        imported[name] = found & set(known) - {name}
    return imported


def layer_of(module: str) -> int:
    """The rank of a module's layer; the package root (its version and lazy names) is below all."""
    parts = module.split(".")
    if len(parts) == 1:
        return -1
    if parts[1] == "__main__":
        return RANK["cli"]
    return RANK[parts[1]]


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan), each an import loop."""
    index, low, stack, on_stack, found = {}, {}, [], set(), []

    def visit(node: str) -> None:
        index[node] = low[node] = len(index)
        stack.append(node)
        on_stack.add(node)
        for target in graph[node]:
            if target not in index:
                visit(target)
                low[node] = min(low[node], low[target])
            elif target in on_stack:
                low[node] = min(low[node], index[target])
        if low[node] == index[node]:
            component = []
            while True:
                member = stack.pop()
                on_stack.discard(member)
                component.append(member)
                if member == node:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for node in sorted(graph):
        if node not in index:
            visit(node)
    return found


def test_the_cycle_finder_sees_a_loop_of_three():
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert cycles({"a": {"b"}, "b": {"c"}, "c": set()}) == []


def test_every_module_sits_in_a_layer():
    unplaced = [m for m in modules() if m.count(".") >= 1 and m.split(".")[1] not in RANK and m != "fessim.__main__"]
    assert unplaced == []


def test_no_import_runs_up_a_layer():
    imported = imports_by_module()
    assert len(imported) > 50 and "fessim.sim.loop" in imported["fessim.cli.main"]  # the walk sees the package
    upward = sorted(f"{a} -> {b}" for a, deps in imported.items() for b in deps if layer_of(b) > layer_of(a))
    assert upward == []


def test_no_import_loop_of_any_length():
    assert cycles(imports_by_module()) == []


def test_few_files_directly_in_the_package():
    files = [p.name for p in (SOURCE / "fessim").iterdir() if p.is_file()]
    assert len(files) < 12, files


NAME_COMPARISON = re.compile(r"""(==|!=|\bin\b)\s*[(\[{]?\s*["'](cycling|rowing|knee[-_]extension)["']"""
                             r"""|["'](cycling|rowing)["']\s*(==|!=)""")


@pytest.mark.parametrize("text, compares", [('if exercise.name == "cycling":', True),
                                            ("x = name in ('rowing', 'cycling')", True),
                                            ('"rowing" != kind', True),
                                            ('EXERCISE = "cycling"', False)])
def test_the_name_comparison_pattern(text, compares):
    assert bool(NAME_COMPARISON.search(text)) is compares


def test_no_exercise_name_compared_outside_the_exercises():
    found = [f"{path.relative_to(SOURCE)}:{number}: {line.strip()}"
             for path in (SOURCE / "fessim").rglob("*.py") if "exercises" not in path.parts
             for number, line in enumerate(path.read_text().splitlines(), 1) if NAME_COMPARISON.search(line)]
    assert found == []
