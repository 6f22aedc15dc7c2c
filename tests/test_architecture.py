"""The package's shape, read from its source (AST): imports run one way through the pipeline's layers, no
module imports itself round a cycle, a deferred import is only for an optional or heavy third-party library,
no private name crosses a module boundary, and modules and functions stay small enough to read."""

import ast
import re
import sys
from pathlib import Path

import pytest

PACKAGE = Path(__file__).parent.parent / "diffwear_ti"
DEVELOPERS_GUIDE = Path(__file__).parent.parent / "docs" / "developers.md"
LAYERS = (
    "core",
    "config",
    "physics",
    "engine",
    "contact",
    "results",
    "study",
    "runs",
    "answers",
    "report",
    "commands",
    "cli",
)
"""Pipeline order: a module imports only from its own layer and the layers before it."""
DEFERRED_OK = {"dask", "distributed", "xarray", "netCDF4", "h5netcdf", "matplotlib", "scipy"}
"""Third-party libraries that are optional extras or slow to import, so imported where they are used."""
TAICHI_AT_START_UP = {"engine.backend", "commands.start"}
"""Taichi is imported when the command line starts (``commands.start.start_up``, under held interrupts with the
commands that import the engine) or Taichi is initialised, not when the backend module is."""
CLI_IMPORTS = {"commands", "core", "config"}
"""The layers the command line imports: it parses the flags (config for their choices, such as the templates'
names), calls the commands layer's function with their values and maps the errors to exit statuses (core)."""
MAX_MODULE_LINES = 500
MAX_FUNCTION_LINES = 60


def modules():
    """{dotted name relative to the package: parsed tree} of every module."""
    out = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = path.relative_to(PACKAGE).with_suffix("").parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        out[name] = (path, ast.parse(path.read_text(), str(path)))
    return out


MODULES = modules()


def is_package(name):
    return (PACKAGE.joinpath(*name.split(".")) / "__init__.py").is_file() if name else True


def imports(name, tree):
    """(target, is_deferred, imported names, line) of every import: target a package module's dotted name (relative
    to the package) or a third-party/standard top-level name prefixed by '!'."""
    own_package = name if is_package(name) else name.rpartition(".")[0]
    in_function = {
        id(inner)
        for node in ast.walk(tree)
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef))
        for inner in ast.walk(node)
    }
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                root = alias.name.split(".")[0]
                target = (
                    alias.name.split(".", 1)[1]
                    if root == "diffwear_ti" and "." in alias.name
                    else ("" if root == "diffwear_ti" else "!" + root)
                )
                yield target, id(node) in in_function, [], node.lineno
        elif isinstance(node, ast.ImportFrom):
            if node.module == "__future__":
                continue
            if node.level:
                base = own_package.split(".") if own_package else []
                base = base[: len(base) - (node.level - 1)] if node.level > 1 else base
                target = ".".join(base + ([node.module] if node.module else []))
            elif node.module.split(".")[0] == "diffwear_ti":
                target = node.module.partition(".")[2]
            else:
                yield "!" + node.module.split(".")[0], id(node) in in_function, [], node.lineno
                continue
            names = [a.name for a in node.names]
            submodules = [f"{target}.{n}".lstrip(".") for n in names if f"{target}.{n}".lstrip(".") in MODULES]
            for sub in submodules:
                yield sub, id(node) in in_function, [], node.lineno
            yield (
                target,
                id(node) in in_function,
                [n for n in names if f"{target}.{n}".lstrip(".") not in MODULES],
                node.lineno,
            )


def layer(name):
    return name.split(".")[0] if name else "__init__"


def rank(name):
    return len(LAYERS) if layer(name) == "__init__" else LAYERS.index(layer(name))


def test_every_module_is_in_a_layer():
    assert {layer(n) for n in MODULES} <= set(LAYERS) | {"__init__"}


def test_imports_run_one_way():
    """A module imports only its own layer and the layers before it (the package's __init__, the public face,
    may import any)."""
    wrong = []
    for name, (path, tree) in MODULES.items():
        for target, _, _, line in imports(name, tree):
            if not target.startswith("!") and target in MODULES and rank(target) > rank(name):
                wrong.append(f"{path.relative_to(PACKAGE.parent)}:{line}: {layer(name)} imports {target}")
    assert not wrong, "\n".join(wrong)


def test_no_import_cycle():
    graph = {
        name: {
            t
            for t, _, _, _ in imports(name, tree)
            if t in MODULES and t != name and not (is_package(t) and name.startswith(t + "."))
        }
        for name, (_, tree) in MODULES.items()
    }
    state = {}

    def visit(node, path):
        if state.get(node) == "done":
            return None
        if state.get(node) == "open":
            return path[path.index(node) :] + [node]
        state[node] = "open"
        for nxt in sorted(graph[node]):
            cycle = visit(nxt, path + [node])
            if cycle:
                return cycle
        state[node] = "done"
        return None

    for name in sorted(graph):
        cycle = visit(name, [])
        assert cycle is None, " -> ".join(cycle)


def beyond_parsing(name, tree):
    """(target, line) of every import of a cli module outside CLI_IMPORTS, cli itself and the standard library."""
    for target, _, _, line in imports(name, tree):
        if target.startswith("!"):
            if target[1:] not in sys.stdlib_module_names:
                yield target[1:], line
        elif layer(target) not in CLI_IMPORTS | {"cli"}:
            yield target, line


def test_cli_only_parses():
    """cli/ imports the commands layer, core, config and the standard library, and nothing else: no engine, run or
    report of its own, and no third-party library (Taichi comes with the commands, at start-up)."""
    wrong = [
        f"{path.relative_to(PACKAGE.parent)}:{line}: cli imports {target}"
        for name, (path, tree) in MODULES.items()
        if layer(name) == "cli"
        for target, line in beyond_parsing(name, tree)
    ]
    assert not wrong, "\n".join(wrong)
    assert any(layer(name) == "cli" for name in MODULES)


def test_deferred_imports_are_optional_or_heavy_libraries():
    """Inside a function only: Dask, xarray and NetCDF, matplotlib, SciPy (the float64 reference's banded solver),
    and Taichi at start-up. The package's own modules and everything else are imported at the top."""
    wrong = []
    for name, (path, tree) in MODULES.items():
        for target, deferred, _, line in imports(name, tree):
            if not deferred:
                continue
            library = target[1:] if target.startswith("!") else None
            if library in DEFERRED_OK or (library == "taichi" and name in TAICHI_AT_START_UP):
                continue
            if name == "" and not library:  # the public face loads its names on first use (no Taichi at import)
                continue
            if name == "commands.start" and layer(target) == "commands":  # the commands, with Taichi, at start-up
                continue
            what = target.lstrip("!") or "diffwear_ti"
            wrong.append(f"{path.relative_to(PACKAGE.parent)}:{line}: deferred import of {what}")
    assert not wrong, "\n".join(wrong)


def test_no_private_name_crosses_a_module_boundary():
    wrong = []
    for name, (path, tree) in MODULES.items():
        for target, _, names, line in imports(name, tree):
            if target.startswith("!"):
                continue
            wrong += [
                f"{path.relative_to(PACKAGE.parent)}:{line}: {target}.{n}"
                for n in names
                if n.startswith("_") and not n.startswith("__")
            ]
        aliases = {
            a.asname or a.name
            for node in ast.walk(tree)
            if isinstance(node, ast.ImportFrom) and node.level
            for a in node.names
        }
        for node in ast.walk(tree):
            if (
                isinstance(node, ast.Attribute)
                and isinstance(node.value, ast.Name)
                and node.value.id in aliases
                and node.attr.startswith("_")
                and not node.attr.startswith("__")
            ):
                wrong.append(f"{path.relative_to(PACKAGE.parent)}:{node.lineno}: {node.value.id}.{node.attr}")
    assert not wrong, "\n".join(wrong)


def test_tests_use_no_private_name():
    wrong = []
    for path in sorted(Path(__file__).parent.glob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("diffwear_ti"):
                wrong += [
                    f"{path.name}:{node.lineno}: {a.name}"
                    for a in node.names
                    if a.name.startswith("_") and not a.name.startswith("__")
                ]
    assert not wrong, "\n".join(wrong)


@pytest.mark.parametrize("name", sorted(MODULES), ids=lambda n: n or "__init__")
def test_modules_and_functions_are_small(name):
    path, tree = MODULES[name]
    lines = len(path.read_text().splitlines())
    assert lines <= MAX_MODULE_LINES, f"{path.relative_to(PACKAGE.parent)}: {lines} lines"
    long = [
        f"{node.name} ({node.end_lineno - node.lineno + 1} lines)"
        for node in ast.walk(tree)
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef))
        and node.end_lineno - node.lineno + 1 > MAX_FUNCTION_LINES
    ]
    assert not long, f"{path.relative_to(PACKAGE.parent)}: " + ", ".join(long)


def test_engine_is_its_host_and_what_the_host_launches():
    """engine/ is the Taichi engine and its host: every module of it is imported, directly or not, by
    engine.host. The NumPy analyses beside the engine (the reference passages, the quasi-static contact) are
    contact/'s."""
    reached, todo = set(), ["engine.host"]
    while todo:
        name = todo.pop()
        if name not in reached:
            reached.add(name)
            todo += [target for target, _, _, _ in imports(name, MODULES[name][1]) if target in MODULES]
    beside = sorted(name for name in MODULES if name.startswith("engine.") and name not in reached)
    assert not beside, "engine/ modules the host does not use: " + ", ".join(beside)


def test_contact_analyses_launch_no_kernel():
    """contact/ defines no Taichi kernel or function and imports no Taichi itself: it reads the engine's NumPy
    twins and tables."""
    wrong = []
    for name, (path, tree) in MODULES.items():
        if layer(name) != "contact":
            continue
        wrong += [
            f"{path.relative_to(PACKAGE.parent)}:{line}: imports taichi"
            for target, _, _, line in imports(name, tree)
            if target == "!taichi"
        ]
        wrong += [
            f"{path.relative_to(PACKAGE.parent)}:{node.lineno}: {node.name} is a Taichi {decorator.attr}"
            for node in ast.walk(tree)
            if isinstance(node, ast.FunctionDef)
            for decorator in node.decorator_list
            if isinstance(decorator, ast.Attribute) and decorator.attr in ("kernel", "func")
        ]
    assert not wrong, "\n".join(wrong)


MAX_STAGE_ARGUMENTS = 10
"""A kernel stage (a ``ti.func`` of engine/) takes the launch's bundles, not loose tables: at most this many
arguments. The physics twins keep their NumPy twin's signature."""


def stage_arguments(tree):
    """{name: argument count} of every ``ti.func`` in a module's tree."""
    return {
        node.name: len(node.args.args)
        for node in ast.walk(tree)
        if isinstance(node, ast.FunctionDef)
        and any(isinstance(d, ast.Attribute) and d.attr == "func" for d in node.decorator_list)
    }


def test_kernel_stages_take_bundles():
    wide = [
        f"{name}.{func} ({count} arguments)"
        for name, (path, tree) in MODULES.items()
        if name.startswith("engine.")
        for func, count in stage_arguments(tree).items()
        if count > MAX_STAGE_ARGUMENTS
    ]
    assert not wide, ", ".join(wide)
    wide_example = ast.parse("@ti.func\ndef f(" + ", ".join(f"a{i}" for i in range(11)) + "):\n    pass\n")
    assert stage_arguments(wide_example) == {"f": 11}


def test_the_rule_catches_what_it_forbids(tmp_path):
    """The checks above fail on an upward, a deferred and a private import, and on a cli import beyond parsing (so a
    green run means something)."""
    tree = ast.parse("def f():\n    from ..runs.sweep import _assign\n")
    found = list(imports("engine.track", tree))
    assert ("runs.sweep", True, ["_assign"], 2) in found
    assert rank("runs.sweep") > rank("engine.track")
    cli_tree = ast.parse(
        "import os\nimport numpy\nfrom ..engine.backend import held_interrupts\nfrom ..commands.start import start_up\n"
    )
    assert sorted(beyond_parsing("cli", cli_tree)) == [("engine.backend", 3), ("numpy", 2)]


def module_map(text):
    """{dotted name relative to the package} of every module the developer's guide's map (its section "The map")
    names: the package's ``diffwear_ti/__init__.py``, each layer's bullet ``- `layer/`: ...`` (the layer's package),
    and in a bullet each `name.py` in backquotes, a module of the bullet's layer, or of the layer it starts with
    (`physics/hardness_fit.py` in another layer's bullet); a folder of the project (`studies/x.py`) is no module,
    and a module names the packages it lies in."""
    section = text.split("\n## The map\n", 1)[1].split("\n## ", 1)[0]
    named = {""} if "diffwear_ti/__init__.py" in section else set()
    for bullet in re.split(r"\n(?=- `)", section):
        heading = re.match(r"- `(\w+)/`:", bullet)
        if not heading:
            continue
        for path in re.findall(r"`([\w/]+)\.py`", bullet[heading.end() :]):
            parts = path.split("/")
            if parts[0] not in LAYERS and len(parts) > 1 and (PACKAGE.parent / parts[0]).is_dir():
                continue
            parts = parts if parts[0] in LAYERS else [heading[1], *parts]
            parts = parts[:-1] if parts[-1] == "__init__" else parts
            named |= {".".join(parts[:n]) for n in range(1, len(parts) + 1)}
        named.add(heading[1])
    return named


def test_the_module_map_names_every_module():
    """docs/developers.md's map names every module of the package and no module that is not there."""
    named = module_map(DEVELOPERS_GUIDE.read_text())
    missing, gone = sorted(set(MODULES) - named), sorted(named - set(MODULES))
    assert not missing, f"{DEVELOPERS_GUIDE.name}'s module map lacks " + ", ".join(missing)
    assert not gone, f"{DEVELOPERS_GUIDE.name}'s module map names modules the package lacks: " + ", ".join(gone)


def test_the_module_map_is_read_as_written():
    text = (
        "# Guide\n\n## The map\n\n```\ndiffwear_ti/__init__.py   the public API\n```\n\n"
        "- `core/`: `errors.py` (`ParameterError`); `atomic.py`\n  (writes), and `physics/hertz.py`.\n"
        "- `cli/`: `__init__.py` (`main`); `sub/a.py`, beside `studies/x.py`.\n\n## Next\n\n- `runs/`: `x.py`\n"
    )
    assert module_map(text) == {
        "",
        "core",
        "core.errors",
        "core.atomic",
        "physics",
        "physics.hertz",
        "cli",
        "cli.sub",
        "cli.sub.a",
    }
