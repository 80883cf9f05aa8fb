"""The architecture, checked from the source: layers are folders and imports only go down.

Layers, lowest first (each may import only itself and the ones below)::

    0  sim.errors, sim.io          the foundation every layer uses
    1  sim.geometry                numpy, shapely, numba; never mujoco
    2  controllers                 the local view and the laws
    3  sim.world                   MJCF, the MuJoCo loop, ray casts
    4  sim.experiments             scenarios, runs, sweeps, the reproduction
    5  sim.viz                     videos and figures from recordings
    5  sim.envs                    the PettingZoo and Gymnasium environments
    6  sim.cli                     argument parsing and error mapping

The checks read the files with :mod:`ast`; nothing is imported.
"""

from __future__ import annotations

import ast
import io
import re
import tokenize
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("sim", "controllers")
FOUNDATION = {"sim.errors", "sim.io", "sim", "sim.__main__"}
LAYERS = {
    "sim.errors": 0,
    "sim.io": 0,
    "sim.geometry": 1,
    "controllers": 2,
    "sim.world": 3,
    "sim.experiments": 4,
    "sim.viz": 5,
    "sim.envs": 5,
    "sim.cli": 6,
}
MAX_MODULE_LINES = 700
MAX_FUNCTION_LINES = 120
LAZY_OK = {"mujoco", "matplotlib", "dask", "distributed", "imageio", "imageio_ffmpeg", "visilibity", "ezdxf"}
"""Heavy optional libraries that may be imported inside a function (with a one-line reason)."""
HISTORY = re.compile(
    r"\bissue\s*#?\s*\d+|\bclosing notes?\b|\bsession\s+\d+\b|\bprevious(ly)? (version|session)\b", re.I
)


def _modules():
    for top in PACKAGES:
        for path in sorted((ROOT / top).rglob("*.py")):
            rel = path.relative_to(ROOT).with_suffix("")
            parts = list(rel.parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            yield ".".join(parts), path


MODULES = dict(_modules())


def _layer(module: str) -> int | None:
    best = None
    for prefix, layer in LAYERS.items():
        if module == prefix or module.startswith(prefix + "."):
            if best is None or len(prefix) > len(best[0]):
                best = (prefix, layer)
    return None if best is None else best[1]


def _imports(tree: ast.AST, module: str):
    """(imported module, names, node, inside a function) for every import of the project."""
    functions = [n for n in ast.walk(tree) if isinstance(n, ast.FunctionDef | ast.AsyncFunctionDef)]
    inner = {id(n) for f in functions for n in ast.walk(f) if n is not f}
    package = module if MODULES.get(module, Path()).name == "__init__.py" else module.rpartition(".")[0]
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield alias.name, [], node, id(node) in inner
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join([*anchor, base] if base else anchor)
            yield base, [a.name for a in node.names], node, id(node) in inner


def _parsed():
    for module, path in MODULES.items():
        yield module, path, ast.parse(path.read_text(), filename=str(path))


PARSED = list(_parsed())


def test_every_module_belongs_to_a_layer():
    stray = [m for m in MODULES if m not in FOUNDATION and _layer(m) is None]
    assert not stray, f"modules outside the layer folders: {stray}"


def test_no_upward_imports():
    upward = []
    for module, path, tree in PARSED:
        mine = _layer(module) if module not in ("sim", "sim.__main__") else 7
        for target, names, node, _ in _imports(tree, module):
            targets = [target] + [f"{target}.{n}" for n in names if f"{target}.{n}" in MODULES]
            for t in targets:
                theirs = _layer(t)
                if theirs is not None and theirs > mine:
                    upward.append(f"{path.relative_to(ROOT)}:{node.lineno} imports {t}")
    assert not upward, "\n".join(upward)


def test_only_the_entry_point_imports_the_command_line():
    users = [
        f"{path.relative_to(ROOT)}:{node.lineno}"
        for module, path, tree in PARSED
        if not module.startswith("sim.cli") and module != "sim.__main__"
        for target, _, node, _ in _imports(tree, module)
        if target == "sim.cli" or target.startswith("sim.cli.")
    ]
    assert not users, users


def test_no_private_name_crosses_a_module():
    crossing = []
    for module, path, tree in PARSED:
        project_aliases = {}
        for target, names, node, _ in _imports(tree, module):
            if target.split(".")[0] not in PACKAGES:
                continue
            for name in names:
                if name.startswith("_") and not name.startswith("__"):
                    crossing.append(f"{path.relative_to(ROOT)}:{node.lineno} imports {target}.{name}")
            if any(part.startswith("_") and not part.startswith("__") for part in target.split(".")):
                crossing.append(f"{path.relative_to(ROOT)}:{node.lineno} imports private module {target}")
            if isinstance(node, ast.ImportFrom):
                for alias in node.names:
                    if f"{target}.{alias.name}" in MODULES:
                        project_aliases[alias.asname or alias.name] = f"{target}.{alias.name}"
            else:
                for alias in node.names:
                    if alias.asname:
                        project_aliases[alias.asname] = alias.name
        for node in ast.walk(tree):
            if (
                isinstance(node, ast.Attribute)
                and isinstance(node.value, ast.Name)
                and node.value.id in project_aliases
                and node.attr.startswith("_")
                and not node.attr.startswith("__")
            ):
                crossing.append(
                    f"{path.relative_to(ROOT)}:{node.lineno} uses {project_aliases[node.value.id]}.{node.attr}"
                )
    assert not crossing, "\n".join(crossing)


@pytest.mark.parametrize("module", sorted(MODULES))
def test_module_and_function_sizes(module):
    path = MODULES[module]
    text = path.read_text()
    lines = len(text.splitlines())
    assert lines <= MAX_MODULE_LINES, f"{path.relative_to(ROOT)}: {lines} lines"
    long = [
        f"{node.name} ({node.end_lineno - node.lineno + 1} lines)"
        for node in ast.walk(ast.parse(text))
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef)
        and node.end_lineno - node.lineno + 1 > MAX_FUNCTION_LINES
    ]
    assert not long, f"{path.relative_to(ROOT)}: {long}"


def test_one_exception_base():
    """Every exception class is defined in sim/errors.py and derives from ViscovError there."""
    stray = []
    errors_tree = ast.parse(MODULES["sim.errors"].read_text())
    defined = {
        n.name: [ast.unparse(b) for b in n.bases] for n in errors_tree.body if isinstance(n, ast.ClassDef)
    }
    for module, path, tree in PARSED:
        if module == "sim.errors":
            continue
        for node in ast.walk(tree):
            if isinstance(node, ast.ClassDef):
                bases = {ast.unparse(b).rpartition(".")[2] for b in node.bases}
                if bases & ({"Exception", "BaseException", "ValueError", "RuntimeError"} | set(defined)):
                    stray.append(f"{path.relative_to(ROOT)}:{node.lineno} class {node.name}")
    assert not stray, "exception classes outside sim/errors.py:\n" + "\n".join(stray)

    def roots(name):
        if name == "ViscovError":
            return {"ViscovError"}
        parents = [b for b in defined.get(name, []) if b in defined]
        return set().union(*(roots(p) for p in parents)) if parents else {name}

    assert {r for n in defined for r in roots(n)} == {"ViscovError"}


def test_imports_sit_at_the_top_except_heavy_optional_ones():
    lazy = []
    for module, path, tree in PARSED:
        for target, _, node, inside in _imports(tree, module):
            if inside and target.split(".")[0] not in LAZY_OK:
                lazy.append(f"{path.relative_to(ROOT)}:{node.lineno} imports {target} inside a function")
    assert not lazy, "\n".join(lazy)


def test_comments_explain_the_code_not_its_history():
    found = []
    for _, path, _ in PARSED:
        text = path.read_text()
        for tok in tokenize.generate_tokens(io.StringIO(text).readline):
            if tok.type in (tokenize.COMMENT, tokenize.STRING) and HISTORY.search(tok.string):
                found.append(
                    f"{path.relative_to(ROOT)}:{tok.start[0]}: {HISTORY.search(tok.string).group(0)!r}"
                )
    assert not found, "\n".join(found)
