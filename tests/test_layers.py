"""The import layers: nothing lower imports anything higher, and no module imports itself round a cycle.

Imports inside functions count too: a local import hides a cycle from Python, not from the design.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "src" / "surrogate"

# Bottom to top. A module may import its own layer or lower ones (acyclically), never a higher one.
LAYERS: list[list[str]] = [
    [
        "_version",
        "_kernel_cache",
        "_checks",
        "_files",
        "paths",
        "_superellipse",
        "materials",
        "finger",
        "frame",
        "geometry",
        "quality",
        "fe.strip",
        "fe._hermite",
        "fe.assembly",
    ],
    ["objects", "fe.beam", "fe._contact_kernel"],
    ["fe.contact", "fe.solver"],
    ["fe.touch", "fe._bordered", "fe.press_result", "fe._reconverge", "fe._fold", "fe._path", "fe.closing", "fe"],
    # the physics ends here: numpy, scipy and numba only
    ["contact_points", "grasp_types", "grasp_score", "placement", "simulate"],
    [
        "_bar",
        "fitting",
        "export",
        "targets",
        "plotting",
        "continuum",
        "continuum.mesh",
        "continuum.linear",
        "continuum.nonlinear",
        "continuum.compare",
        "continuum._strip_mesh",
        "continuum._strip_solid",
        "continuum._strip_kinematics",
        "continuum._strip_constraints",
        "continuum.strip",
    ],
    ["data", "queries", "jobs", "_pool"],
    ["generate_settings", "sampling", "chunk_worker", "chunk_store", "chunk_runners"],  # the parts of generate
    ["generate"],
    ["networks", "spread", "model", "model_files", "training_data", "scores", "baseline_fits", "fit_numerics"],
    ["module"],
    ["calibration"],
    ["progress", "tracking"],
    ["training_config", "training_record", "training"],
    ["mlflow_model", "selector_model", "baselines", "answers", "objective", "search", "verify", "select"],
    ["pareto", "acquisition"],
    [
        "active",
        "_evaluate_truth",
        "_evaluate_plot",
        "evaluate",
        "report._tables",
        "report._continuum",
        "report._choosing",
        "report._speed",
        "report.physics",
        "report.results",
    ],
    ["report.headline"],
    ["report", "report.__main__"],
    ["_cli_base", "_cli_solve", "_cli_design", "_cli_files"],  # the subcommands of cli
    ["cli", ""],  # "" is the package root, the public API
]


def module_name(path: Path, root: Path) -> str:
    parts = list(path.relative_to(root).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def import_graph(root: Path) -> dict[str, set[str]]:
    """Module (dotted, relative to the package; "" the root) -> the package modules it imports."""
    modules = {module_name(p, root) for p in root.rglob("*.py")}
    graph: dict[str, set[str]] = {}
    for path in root.rglob("*.py"):
        name = module_name(path, root)
        package = name if path.name == "__init__.py" else name.rpartition(".")[0]
        deps: set[str] = set()
        for node in ast.walk(ast.parse(path.read_text())):
            targets: list[str] = []
            if isinstance(node, ast.ImportFrom):
                if node.level:
                    base = package.split(".") if package else []
                    base = base[: len(base) - (node.level - 1)] if node.level > 1 else base
                    target = ".".join(base + ([node.module] if node.module else []))
                elif (node.module or "").split(".")[0] == "surrogate":
                    target = node.module.partition(".")[2]
                else:
                    continue
                targets = [target] + [f"{target}.{a.name}".lstrip(".") for a in node.names]
            elif isinstance(node, ast.Import):
                targets = [a.name.partition(".")[2] for a in node.names if a.name.split(".")[0] == "surrogate"]
            deps |= {t for t in targets if t in modules}
        graph[name] = deps - {name}
    return graph


def violations(graph: dict[str, set[str]], layers: list[list[str]]) -> list[str]:
    """Upward imports, unplaced modules and cycles, one line each."""
    level = {m: i for i, layer in enumerate(layers) for m in layer}
    found = [f"{m or '(root)'} is in no layer" for m in sorted(graph) if m not in level]
    for m, deps in sorted(graph.items()):
        for d in sorted(deps):
            if m in level and d in level and level[d] > level[m]:
                found.append(f"{m or '(root)'} (layer {level[m]}) imports {d} (layer {level[d]})")
    state: dict[str, int] = {}

    def visit(m: str, stack: list[str]) -> None:
        state[m] = 1
        for d in sorted(graph.get(m, ())):
            if state.get(d) == 1:
                cycle = stack[stack.index(d) :] + [d] if d in stack else [m, d]
                found.append("cycle: " + " -> ".join(c or "(root)" for c in cycle))
            elif d not in state:
                visit(d, stack + [d])
        state[m] = 2

    for m in sorted(graph):
        if m not in state:
            visit(m, [m])
    return found


def test_the_package_keeps_its_layers_and_has_no_cycles():
    assert violations(import_graph(PACKAGE), LAYERS) == []


@pytest.mark.parametrize(
    "source, word",
    [
        ("from .training import run\n", "geometry (layer 0) imports training"),
        ("def f():\n    from .select import predict_design\n", "geometry (layer 0) imports select"),
        ("import surrogate.model\n", "geometry (layer 0) imports model"),
    ],
)
def test_an_upward_import_is_caught_even_inside_a_function(tmp_path, source, word):
    copy = tmp_path / "surrogate"
    for path in PACKAGE.rglob("*.py"):
        target = copy / path.relative_to(PACKAGE)
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_text(path.read_text() + ("\n" + source if path.name == "geometry.py" else ""))
    assert word in "\n".join(violations(import_graph(copy), LAYERS))


def test_a_cycle_is_caught():
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a"}}
    assert any(v.startswith("cycle: ") for v in violations(graph, [["a", "b", "c"]]))


@pytest.mark.parametrize("module", ["surrogate.select", "surrogate.calibration"])
def test_the_design_tool_and_a_calibration_worker_do_not_load_lightning(module):
    """A design query needs no training stack; a calibration fold's spawned worker imports its
    module to run `fit_and_predict`, and Lightning would add 4.5 s to its start."""
    import subprocess
    import sys

    probe = f"import {module}, sys; print(sorted(m for m in sys.modules if m.split('.')[0] == 'lightning'))"
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


def test_the_package_root_shows_predict_design_itself_and_imports_torch_only_when_asked():
    import subprocess
    import sys

    probe = (
        "import sys, inspect, surrogate; before = 'torch' in sys.modules; "
        "import surrogate.select as s; print(before, surrogate.predict_design is s.predict_design, "
        "'min_feasible' in inspect.signature(surrogate.predict_design).parameters)"
    )
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True).stdout
    assert out.split() == ["False", "True", "True"]


PHYSICS_LAYERS = 5  # LAYERS[:5]: up to `simulate`, where the physics ends
PHYSICS_IMPORTS = {"numpy", "scipy", "numba", "threadpoolctl"}  # threadpoolctl: one BLAS thread for the banded solves


def test_the_physics_imports_numerical_libraries_only():
    import sys

    physics = {m for layer in LAYERS[:PHYSICS_LAYERS] for m in layer if m}
    assert "simulate" in physics and "model" not in physics
    found = []
    for name in sorted(physics):
        path = PACKAGE / (name.replace(".", "/") + ".py")
        path = path if path.exists() else PACKAGE / name.replace(".", "/") / "__init__.py"
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                tops = [alias.name.split(".")[0] for alias in node.names]
            elif isinstance(node, ast.ImportFrom) and not node.level:
                tops = [(node.module or "").split(".")[0]]
            else:
                continue
            extra = [t for t in tops if t not in PHYSICS_IMPORTS | set(sys.stdlib_module_names) | {"surrogate"}]
            found += [f"{name} imports {t}" for t in extra]
    assert found == []


MAX_MODULE_LINES, MAX_BODY_LINES = 300, 60


def _numba_kernel(node: ast.FunctionDef) -> bool:
    return any("jit" in ast.unparse(d) or "numba" in ast.unparse(d) for d in node.decorator_list)


def test_modules_and_functions_stay_small_outside_numba_kernels():
    """One job per module: at most 300 lines a module and 60 a function body (after its docstring)."""
    found = []
    for path in sorted(PACKAGE.rglob("*.py")):
        source = path.read_text()
        tree = ast.parse(source)
        kernels = [n for n in ast.walk(tree) if isinstance(n, ast.FunctionDef) and _numba_kernel(n)]
        kernel_lines = sum(n.end_lineno - n.lineno + 1 for n in kernels)
        if len(source.splitlines()) - kernel_lines > MAX_MODULE_LINES:
            found.append(f"{path.relative_to(PACKAGE)}: {len(source.splitlines())} lines")
        for node in ast.walk(tree):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)) and not _numba_kernel(node):
                body = node.body[1:] if ast.get_docstring(node) and len(node.body) > 1 else node.body
                length = node.end_lineno - body[0].lineno + 1
                if length > MAX_BODY_LINES:
                    found.append(f"{path.relative_to(PACKAGE)}: {node.name} has a {length}-line body")
    assert found == []
