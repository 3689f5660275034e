"""The layout is the architecture: layers import only downwards, no import cycles, short units.

The import graph is read from the source (every ``import`` statement, also those inside
functions and under ``TYPE_CHECKING``), not from what happens to be imported at run time.
``python tests/test_architecture.py`` prints the figures.
"""

from __future__ import annotations

import ast
import re
import subprocess
import sys
from collections import defaultdict
from pathlib import Path

import pytest

SOURCE = Path(__file__).resolve().parents[1] / "src" / "srsik"

#: Layers from the bottom up. A module may import its own layer and the layers below it.
LAYERS: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("base", ("srsik.exceptions", "srsik._validation")),
    ("model", ("srsik.model",)),
    ("method", ("srsik.method",)),
    ("kernels", ("srsik._kernels",)),
    ("solvers", ("srsik.solvers",)),
    ("paths", ("srsik.paths",)),
    ("motion", ("srsik.motion",)),
    ("ik", ("srsik.position_ik",)),
    ("servo", ("srsik.servo",)),
    ("maps", ("srsik.maps",)),
    ("viewer", ("srsik.viewer",)),
    ("package", ("srsik", "srsik._compat")),
    ("reproduce", ("srsik.reproduce",)),
    ("application", ("srsik.bench", "srsik.cli", "srsik.view_cli", "srsik.__main__")),
)
#: The library: what ``import srsik`` may load.
LIBRARY = (
    "base",
    "model",
    "method",
    "kernels",
    "solvers",
    "paths",
    "motion",
    "ik",
    "servo",
    "package",
)
#: Longest function outside the compiled kernels, in lines (signature and docstring included).
MAX_FUNCTION_LINES = 80


def modules(source: Path = SOURCE) -> dict[str, Path]:
    """Module name -> file, for every module of the package in folder ``source``."""
    found = {}
    for path in sorted(source.rglob("*.py")):
        parts = path.relative_to(source.parent).with_suffix("").parts
        if parts[-1] == "__init__":
            parts = parts[:-1]
        found[".".join(parts)] = path
    return found


def _owner(name: str, known: dict[str, Path]) -> str:
    """The module that defines ``name`` (a module, or a name inside one)."""
    while name not in known and "." in name:
        name = name.rsplit(".", 1)[0]
    return name


def import_graph(source: Path = SOURCE) -> dict[str, set[str]]:
    """Module -> the srsik modules it imports anywhere in its source."""
    known = modules(source)
    graph: dict[str, set[str]] = defaultdict(set)
    for name, path in known.items():
        package = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
        for node in ast.walk(ast.parse(path.read_text())):
            targets: list[str] = []
            if isinstance(node, ast.Import):
                targets = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    anchor = package.split(".")[: len(package.split(".")) - node.level + 1]
                    base = ".".join([*anchor, *([base] if base else [])])
                targets = [f"{base}.{alias.name}" for alias in node.names]
            for target in targets:
                if target == "srsik" or target.startswith("srsik."):
                    owner = _owner(target, known)
                    if owner != name:
                        graph[name].add(owner)
    return graph


def private_imports() -> list[tuple[str, str]]:
    """(importer, module._name) where a private name is imported from a module of another folder."""
    known = modules()
    found = []
    for name, path in known.items():
        folder = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
        for node in ast.walk(ast.parse(path.read_text())):
            if not isinstance(node, ast.ImportFrom) or not (node.module or "").startswith("srsik"):
                continue
            source = node.module or ""
            source_folder = (
                source if known[source].name == "__init__.py" else source.rsplit(".", 1)[0]
            )
            for alias in node.names:
                private = alias.name.startswith("_") and not alias.name.startswith("__")
                if private and f"{source}.{alias.name}" not in known and source_folder != folder:
                    found.append((name, f"{source}.{alias.name}"))
    return sorted(found)


def layer_of(name: str) -> int:
    """Index of the layer that holds module ``name``."""
    best, best_length = -1, -1
    for index, (_, prefixes) in enumerate(LAYERS):
        for prefix in prefixes:
            matches = name == prefix or (prefix != "srsik" and name.startswith(prefix + "."))
            if matches and len(prefix) > best_length:
                best, best_length = index, len(prefix)
    if best < 0:
        raise AssertionError(f"module {name} belongs to no layer; add it to LAYERS")
    return best


def upward_imports() -> list[tuple[str, str]]:
    """(importer, imported) pairs where the imported module sits in a higher layer."""
    return sorted(
        (source, target)
        for source, targets in import_graph().items()
        for target in targets
        if layer_of(target) > layer_of(source)
    )


def cycles() -> list[list[str]]:
    """Strongly connected components of the import graph with more than one module."""
    graph = import_graph()
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []

    def visit(node: str) -> None:
        index[node] = low[node] = len(index)
        stack.append(node)
        on_stack.add(node)
        for successor in graph.get(node, ()):
            if successor not in index:
                visit(successor)
                low[node] = min(low[node], low[successor])
            elif successor in on_stack:
                low[node] = min(low[node], index[successor])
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

    for node in modules():
        if node not in index:
            visit(node)
    return found


def long_functions(limit: int = MAX_FUNCTION_LINES) -> list[tuple[int, str]]:
    """(lines, module.function) of every function longer than ``limit`` outside the kernels."""
    found = []
    for name, path in modules().items():
        if layer_of(name) == layer_of("srsik._kernels"):
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                assert node.end_lineno is not None
                length = node.end_lineno - node.lineno + 1
                if length > limit:
                    found.append((length, f"{name}.{node.name}"))
    return sorted(found, reverse=True)


def test_every_module_belongs_to_a_layer() -> None:
    for name in modules():
        layer_of(name)


def test_no_module_imports_a_layer_above_it() -> None:
    assert upward_imports() == []


def test_the_import_graph_has_no_cycles() -> None:
    assert cycles() == []


def test_no_private_name_is_imported_from_another_folder() -> None:
    assert private_imports() == []


def test_the_graph_reader_sees_function_level_typing_and_relative_imports(tmp_path: Path) -> None:
    # A planted package: every kind of import the reader must see, and one it must not count.
    package = tmp_path / "srsik"
    (package / "model").mkdir(parents=True)
    (package / "__init__.py").write_text("")
    (package / "model" / "__init__.py").write_text("from .arm import SRSArm\n")
    (package / "model" / "arm.py").write_text(
        "from typing import TYPE_CHECKING\n"
        "import numpy\n"
        "if TYPE_CHECKING:\n    from srsik.motion import simulate\n"
        "def f():\n    import srsik.cli\n    from ..reproduce.plots import animate\n"
    )
    for name in ("motion", "reproduce/plots", "cli"):
        (package / f"{name}.py").parent.mkdir(parents=True, exist_ok=True)
        (package / f"{name}.py").write_text("")
    graph = import_graph(package)
    assert graph["srsik.model"] == {"srsik.model.arm"}
    assert graph["srsik.model.arm"] == {"srsik.motion", "srsik.cli", "srsik.reproduce.plots"}
    assert all(
        layer_of(target) > layer_of("srsik.model.arm") for target in graph["srsik.model.arm"]
    )


def test_no_function_is_longer_than_the_limit() -> None:
    assert long_functions() == []


@pytest.mark.parametrize("heavy", ["srsik.reproduce", "matplotlib", "numba", "srsik.cli"])
def test_import_srsik_loads_only_the_library(heavy: str) -> None:
    code = f"import sys, srsik; print({heavy!r} in sys.modules)"
    result = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    )
    assert result.stdout.strip() == "False"


def test_all_is_curated_and_sorted() -> None:
    import srsik

    assert list(srsik.__all__) == sorted(srsik.__all__)
    assert len(set(srsik.__all__)) == len(srsik.__all__)
    for name in srsik.__all__:
        assert hasattr(srsik, name), name


DOCS = SOURCE.parents[1] / "docs" / "architecture.md"
README = SOURCE.parents[1] / "README.md"


def _section(text: str, heading: str) -> str:
    """The text of the Markdown section ``## heading`` (up to the next ``## `` heading)."""
    start = text.index(f"\n## {heading}\n")
    end = text.find("\n## ", start + 1)
    return text[start : end if end >= 0 else len(text)]


def module_table(text: str) -> list[str]:
    """The module paths (``srsik/...py``) of the table in section "Modules", in order."""
    return re.findall(r"^\| `(srsik/[^`]+\.py)` \|", _section(text, "Modules"), flags=re.M)


def layer_picture(text: str) -> list[str]:
    """The layer names of the picture in section "Layers", bottom up."""
    block = re.search(r"```\n(.*?)```", _section(text, "Layers"), flags=re.S)
    assert block is not None, "no picture in section Layers"
    names = [line.split()[0] for line in block.group(1).splitlines() if line.strip()]
    return [name for name in reversed(names) if not name.startswith("-")]


def readme_layout(text: str) -> list[str]:
    """The entries listed under ``src/srsik/`` in README's Layout block (``model/``, ``cli.py``)."""
    block = re.search(r"```\n(.*?)```", _section(text, "Layout"), flags=re.S)
    assert block is not None, "no block in README section Layout"
    lines = block.group(1).splitlines()
    start = lines.index("src/srsik/") + 1
    entries = []
    for line in lines[start:]:
        if not line.startswith("  "):
            break
        entries.append(line.split()[0])
    return entries


def table_problems(text: str) -> list[str]:
    """What the module table of ``text`` gets wrong about the package: modules it misses, lists
    twice, or lists although they do not exist."""
    table = module_table(text)
    files = {path.relative_to(SOURCE.parent).as_posix() for path in modules().values()}
    twice = sorted({path for path in table if table.count(path) > 1})
    return (
        [f"missing: {path}" for path in sorted(files - set(table))]
        + [f"twice: {path}" for path in twice]
        + [f"no such module: {path}" for path in sorted(set(table) - files)]
    )


def layout_problems(text: str) -> list[str]:
    """What README's Layout block in ``text`` gets wrong: folders of src/srsik it does not name,
    entries that are not in src/srsik."""
    entries = readme_layout(text)
    folders = {f"{path.parent.name}/" for path in SOURCE.glob("*/__init__.py")}
    return [f"missing: {folder}" for folder in sorted(folders - set(entries))] + [
        f"no such entry: {entry}" for entry in entries if not (SOURCE / entry.rstrip("/")).exists()
    ]


def test_the_module_table_of_the_architecture_page_is_the_package() -> None:
    assert table_problems(DOCS.read_text()) == []


def test_the_layer_picture_of_the_architecture_page_is_the_layer_order() -> None:
    assert layer_picture(DOCS.read_text()) == [name for name, _ in LAYERS]


def test_the_readme_layout_names_every_folder_and_only_what_exists() -> None:
    assert layout_problems(README.read_text()) == []


def test_the_docs_checks_catch_a_stale_layout() -> None:
    # A README block of a flat layout, and a module table with a moved module and one left out.
    stale = "\n## Layout\n\n```\nsrc/srsik/\n  arm.py    the arm\n  solvers/  x\ndocs/ y\n```\n"
    problems = layout_problems(stale)
    assert "no such entry: arm.py" in problems and "missing: model/" in problems
    assert "missing: solvers/" not in problems
    first, second, *rest = module_table(DOCS.read_text())
    listed = [second, *rest, "srsik/arm.py", second]
    rows = "".join(f"| `{path}` | x |\n" for path in listed)
    table = "\n## Modules\n\n| module | concept |\n|---|---|\n" + rows
    assert table_problems(table) == [
        f"missing: {first}",
        f"twice: {second}",
        "no such module: srsik/arm.py",
    ]
    picture = "\n## Layers\n\n```\n  top     x\n  -----\n  bottom  y\n```\n"
    assert layer_picture(picture) == ["bottom", "top"]


def test_test_file_names_are_unique() -> None:
    # The test folders have no __init__.py: pytest imports each file by its base name, so two
    # files of one name in different folders fail at collection.
    names = [path.name for path in Path(__file__).parent.rglob("test_*.py")]
    assert sorted({name for name in names if names.count(name) > 1}) == []


if __name__ == "__main__":
    found = modules()
    lines = sum(len(path.read_text().splitlines()) for path in found.values())
    print(f"modules: {len(found)} ({lines} lines)")
    print(f"import cycles: {len(cycles())}", *cycles(), sep="\n  ")
    print(f"upward imports: {len(upward_imports())}", *upward_imports(), sep="\n  ")
    print(
        f"private names imported across folders: {len(private_imports())}",
        *private_imports(),
        sep="\n  ",
    )
    longest = long_functions()
    print(f"functions over {MAX_FUNCTION_LINES} lines: {len(longest)}", *longest, sep="\n  ")
