"""The shape of the code: the import direction, no import circle, modules and functions of a readable size.

docs/extending.md §6 states the layers; ``[tool.importlinter]`` in pyproject.toml holds them as
import-linter contracts, which the first test runs on the source tree.
"""

import ast
import os
import subprocess
import sys
import sysconfig
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
PRODUCT = ("auvsim", "derivation")
#: Lines a module may have at most (Python and C, outside generated/ and benchmarks/).
MODULE_LINES = 600
#: Lines a function may have at most, unless its docstring says why it is longer ("is long because").
FUNCTION_LINES = 100


def _modules():
    """Every product module: dotted name -> path."""
    out = {}
    for root in PRODUCT:
        for path in sorted((REPO / root).rglob("*.py")):
            parts = list(path.relative_to(REPO).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            out[".".join(parts)] = path
    return out


def _imports(name, path, modules):
    """The product modules ``name`` imports, at any depth of its code (function-level imports count)."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parts = package.split(".")[:len(package.split(".")) - node.level + 1]
                base = ".".join(parts + ([node.module] if node.module else []))
            targets = [f"{base}.{a.name}" if f"{base}.{a.name}" in modules else base for a in node.names]
        else:
            continue
        for target in targets:
            while target and target not in modules:  # a name inside a module: the module
                target = target.rpartition(".")[0]
            if target and target != name:
                found.add(target)
    return found


def test_the_layers_and_the_derivation_contracts_hold():
    """import-linter (a test dependency: pyproject's [test] extra), on the source tree (python -S: a clone's
    files, not an editable install's finder)."""
    import importlinter  # noqa: F401, PLC0415  (missing: install ".[test]"; the test must not skip in CI)
    paths = [str(REPO), sysconfig.get_paths()["purelib"], sysconfig.get_paths()["platlib"]]
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(paths))
    done = subprocess.run([sys.executable, "-S", "-c", "import sys; from importlinter.cli import lint_imports; "
                           "sys.exit(lint_imports())"], cwd=REPO, env=env, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stdout[-4000:] + done.stderr[-2000:]
    assert "Contracts: 2 kept, 0 broken." in done.stdout


def test_no_import_circle_in_the_product():
    modules = _modules()
    graph = {name: _imports(name, path, modules) for name, path in modules.items()}
    # a package's __init__ may gather its own modules: only circles between distinct modules count
    index, low, stack, on_stack, circles = {}, {}, [], set(), []

    def visit(v):  # Tarjan's strongly connected components
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in graph[v]:
            if w.startswith(v + ".") or v.startswith(w + "."):
                continue  # a package and its own modules
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                circles.append(sorted(component))

    sys.setrecursionlimit(max(10000, sys.getrecursionlimit()))
    for name in graph:
        if name not in index:
            visit(name)
    assert len(graph) > 80 and sum(len(v) for v in graph.values()) > 200
    assert not circles, f"import circles: {circles}"


def _sources():
    for folder in ("auvsim", "derivation", "tests", "examples"):
        for path in sorted((REPO / folder).rglob("*")):
            if path.suffix in (".py", ".c", ".h") and "__pycache__" not in path.parts:
                yield path


def test_no_module_over_600_lines():
    long = {str(p.relative_to(REPO)): n for p in _sources() if (n := len(p.read_text().splitlines())) > MODULE_LINES}
    assert not long, f"modules over {MODULE_LINES} lines (split them by concept): {long}"


def test_no_function_over_100_lines_without_a_reason():
    long = []
    for path in _sources():
        if path.suffix != ".py":
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                lines = node.end_lineno - node.lineno + 1
                if lines > FUNCTION_LINES and "is long because" not in (ast.get_docstring(node) or ""):
                    long.append(f"{path.relative_to(REPO)}:{node.lineno} {node.name} ({lines} lines)")
    assert not long, "functions over 100 lines whose docstring does not say why (\"is long because\"):\n" + \
        "\n".join(long)


def test_the_checker_finds_what_it_looks_for():
    """The graph above is not empty by accident: known edges are in it."""
    modules = _modules()
    assert "auvsim.signals.environment" in _imports("auvsim.scenario.water", modules["auvsim.scenario.water"], modules)
    assert "auvsim.plants" in _imports("auvsim.core.metrics", modules["auvsim.core.metrics"], modules)
    assert "derivation.layout" in _imports("auvsim.manifest", modules["auvsim.manifest"], modules)


def test_importing_auvsim_is_light_and_its_names_are_there_when_used():
    """The entry points are imported when first used (auvsim/lazy.py): ``import auvsim`` loads neither xarray,
    pandas, SymPy nor CasADi, and every name and subpackage is still an attribute (``auvsim.core.simulation``)."""
    import subprocess
    import sys

    code = ("import sys, auvsim\n"
            "heavy = sorted(m for m in ('xarray', 'pandas', 'sympy', 'casadi') if m in sys.modules)\n"
            "assert not heavy, heavy\n"
            "assert callable(auvsim.simulate) and auvsim.core.simulation.simulate is auvsim.simulate\n"
            "assert auvsim.scenario.Output and auvsim.campaign.run and auvsim.tune.tune and auvsim.STATE_NAMES\n"
            "assert 'simulate' in dir(auvsim) and 'simulation' in dir(auvsim.core)\n"
            "try:\n    auvsim.nothing\nexcept AttributeError as e:\n    assert 'nothing' in str(e)\n"
            "else:\n    raise SystemExit('no AttributeError')\n")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120,
                          cwd=__import__("tempfile").gettempdir())  # the installed package, not the source folder
    assert done.returncode == 0, done.stderr


def test_the_command_line_is_registered_without_the_heavy_libraries():
    """``auvsim --help`` (and a user error in the arguments) needs argparse and the option definitions only:
    building the parser imports neither xarray, pandas, SciPy, CasADi, SymPy nor matplotlib (it took 3.5 s
    on an idle machine, issue 22)."""
    import subprocess
    import sys

    code = ("import sys\nfrom auvsim.commands import cli\ncli.build_parser()\n"
            "heavy = sorted(m for m in ('xarray', 'pandas', 'scipy', 'casadi', 'sympy', 'matplotlib') "
            "if m in sys.modules)\nassert not heavy, heavy\n")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120,
                          cwd=__import__("tempfile").gettempdir())
    assert done.returncode == 0, done.stderr
