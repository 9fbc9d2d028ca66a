"""The package layout keeps its promises: hunters (agents/) never reach into the pipeline, and a servo-only
evaluation loads neither torch nor SB3 nor mujoco; the import graph has no
circles and no upward edges; the world's and the hunters' kernels take records, not long argument lists."""

import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_the_hunters_do_not_import_the_pipeline():
    for path in (ROOT / "agents").glob("*.py"):
        text = path.read_text()
        assert not re.search(r"^\s*(from|import)\s+pipeline", text, re.M), path.name


def test_a_servo_only_evaluation_imports_no_torch():
    code = ("import sys\nfrom pipeline.evaluation import AgentSpec, evaluate_agent\n"
            "r = evaluate_agent(AgentSpec('servo', 'servo'), 'AmphibianHuntEasy-v1', 2, 0)\n"
            "assert r['capture_rate'] > 0\n"
            "print(sorted(m for m in ('torch', 'stable_baselines3', 'mujoco') if m in sys.modules))\n")
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip().splitlines()[-1] == "[]"


PACKAGES = ("envs", "agents", "pipeline")  # lowest first: a package imports only those before it


def _module_of(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def import_graph() -> dict[str, set[str]]:
    """Each project module -> the project modules it imports, at the top or inside a function (a lazy import
    is still an edge). ``from pkg import name`` counts the submodule pkg.name where there is one, else pkg."""
    import ast

    modules = {_module_of(p): p for pkg in PACKAGES for p in (ROOT / pkg).rglob("*.py")}
    graph: dict[str, set[str]] = {}
    for name, path in modules.items():
        package = name if path.name == "__init__.py" else name.rpartition(".")[0]
        edges = set()
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    up = package.split(".")[: len(package.split(".")) - (node.level - 1)]
                    base = ".".join(up + ([base] if base else []))
                targets = [f"{base}.{a.name}" if f"{base}.{a.name}" in modules else base for a in node.names]
            else:
                continue
            edges |= {t for t in targets if t in modules and t != name}
        graph[name] = edges
    return graph


def find_circle(graph: dict[str, set[str]]) -> list[str] | None:
    """The first import circle found (modules, the first repeated at the end), or None. A package importing its
    own submodules (its re-exports) is no circle."""
    state: dict[str, int] = {}  # 1: on the current path, 2: done

    def visit(m: str, path: list[str]) -> list[str] | None:
        state[m] = 1
        for n in sorted(graph[m]):
            if n.startswith(m + "."):
                continue
            if state.get(n) == 1:
                return path[path.index(n):] + [n]
            if n not in state and (found := visit(n, path + [n])):
                return found
        state[m] = 2
        return None

    for m in sorted(graph):
        if m not in state and (found := visit(m, [m])):
            return found
    return None


def test_the_import_graph_has_no_circles():
    graph = import_graph()
    assert "agents.planner" in graph["agents.servo"] and "envs.hunt.errors" in graph["envs.hunt.scenarios"]
    assert find_circle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert find_circle(graph) is None, " -> ".join(find_circle(graph))


def test_no_package_imports_one_above_it():
    for name, edges in import_graph().items():
        rank = PACKAGES.index(name.split(".")[0])
        above = sorted(e for e in edges if PACKAGES.index(e.split(".")[0]) > rank)
        assert not above, (name, above)


MAX_KERNEL_PARAMETERS = 11  # a kernel wanting more takes a record (`Scene`, `Sight`, `Plan`, a numpy record)


def kernel_signatures(folders: tuple[str, ...]) -> dict[str, int]:
    """Parameters of every numba kernel (a function decorated with numba's jit) under the folders."""
    import ast

    out = {}
    for folder in folders:
        for path in sorted((ROOT / folder).rglob("*.py")):
            for node in ast.walk(ast.parse(path.read_text())):
                if isinstance(node, ast.FunctionDef) and any("jit" in ast.unparse(d) for d in node.decorator_list):
                    a = node.args
                    out[f"{path.relative_to(ROOT)}:{node.name}"] = len(a.posonlyargs) + len(a.args) + len(a.kwonlyargs)
    return out


def test_world_and_hunter_kernels_take_records_not_long_lists():
    sizes = kernel_signatures(("envs/world", "envs/hunt", "agents"))
    assert len(sizes) > 40 and sizes["envs/world/measure.py:measure_one"] == 7  # scene and sight as records
    assert sizes["envs/world/optics.py:project_eye"] == 9 and sizes["agents/planner.py:plan_targets"] == 10
    long = {k: v for k, v in sizes.items() if v > MAX_KERNEL_PARAMETERS}
    assert not long, long
