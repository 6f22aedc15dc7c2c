"""The package's shared constants and its log are each defined once (read from the source's AST): the exit
statuses in commands.exit_codes, pi and the yield law's defaults in core.constants, ``say`` in core.log. A second
definition drifts from the first unseen."""

import ast
import math
from pathlib import Path

PACKAGE = Path(__file__).parent.parent / "diffwear_ti"
YIELD_LAW_DEFAULTS = (90.7, 2.876, 102.0)
"""The paper's yield law Y = -90.7 MPa + 2.876 MPa/HV H and its standard error of 102 MPa."""


def sources():
    for path in sorted(PACKAGE.rglob("*.py")):
        yield path.relative_to(PACKAGE.parent).as_posix(), ast.parse(path.read_text(), str(path))


def definitions(wanted):
    """{name: [file:line, ...]} of every assignment to a name, and every function definition, that ``wanted``
    accepts."""
    found = {}
    for where, tree in sources():
        for node in ast.walk(tree):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                names = [node.name]
            elif isinstance(node, ast.Assign):
                names = [t.id for t in node.targets if isinstance(t, ast.Name)]
            elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
                names = [node.target.id]
            else:
                continue
            for name in names:
                if wanted(name):
                    found.setdefault(name, []).append(f"{where}:{node.lineno}")
    return found


def literals(accept):
    """file:line of every number written in the source that ``accept`` accepts."""
    return [
        f"{where}:{node.lineno}"
        for where, tree in sources()
        for node in ast.walk(tree)
        if isinstance(node, ast.Constant) and isinstance(node.value, float) and accept(node.value)
    ]


def test_exit_statuses_are_defined_once_in_exit_codes():
    found = definitions(lambda name: name.startswith("EXIT_"))
    assert set(found) == {"EXIT_BAD_INPUT", "EXIT_RUNAWAY", "EXIT_INTERRUPTED"}
    assert all(
        places == [places[0]] and places[0].startswith("diffwear_ti/commands/exit_codes.py")
        for places in found.values()
    ), found


def test_say_is_defined_once_in_core_log():
    places = definitions(lambda name: name == "say")["say"]
    assert len(places) == 1 and places[0].startswith("diffwear_ti/core/log.py:"), places


def test_pi_is_written_once_in_core_constants():
    """pi as a number (the kernels take no NumPy constant): core.constants.PI, nowhere else."""
    places = literals(lambda value: math.isclose(value, math.pi, rel_tol=1e-9))
    assert places == [p for p in places if p.startswith("diffwear_ti/core/constants.py")] and len(places) == 1, places


def test_yield_law_defaults_are_written_once_in_core_constants():
    for default in YIELD_LAW_DEFAULTS:
        places = literals(lambda value, default=default: value == default)
        assert len(places) == 1 and places[0].startswith("diffwear_ti/core/constants.py"), (default, places)
