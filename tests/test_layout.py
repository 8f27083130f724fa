"""The layout rules (README, Map of the code): arrows only run down, no import circles, the
control law imports no I/O, and no function or class grows past its size without a stated reason."""

import ast
from collections import defaultdict
from pathlib import Path

import pytest

from conftest import ROOT

PACKAGES = ("autopilot", "sitl_plant", "gcs_tools")

# (importer prefix, forbidden import prefixes): the arrows of the map
FORBIDDEN = [
    ("autopilot", ("sitl_plant", "gcs_tools")),  # what runs onboard needs nothing of the SITL or the GCS
    ("autopilot.control", ("autopilot.msgs", "autopilot.process", "autopilot.roles", "zenoh", "pymavlink", "mcap",
                           "time", "socket", "threading", "logging")),  # the pure law (STYLE.md 1)
    ("sitl_plant.physics", ("sitl_plant.scenario", "sitl_plant.process", "sitl_plant.study", "sitl_plant.metrics",
                            "zenoh", "pymavlink", "mcap")),
    ("sitl_plant.scenario", ("sitl_plant.process", "sitl_plant.study")),
    ("sitl_plant.metrics", ("sitl_plant.process", "sitl_plant.study", "sitl_plant.scenario")),
    ("sitl_plant.study", ("sitl_plant.process", "gcs_tools")),
    ("sitl_plant.process", ("sitl_plant.study", "gcs_tools")),
]
MAX_FUNCTION_LINES = 60
MAX_CLASS_LINES = 160  # "~150": a few lines of slack, then a reason at the top of the class


def _modules():
    for pkg in PACKAGES:
        for p in sorted((ROOT / pkg).rglob("*.py")):
            if "msgs" in p.relative_to(ROOT).parts:
                continue  # generated
            rel = p.relative_to(ROOT).with_suffix("")
            parts = rel.parts[:-1] if rel.name == "__init__" else rel.parts
            yield ".".join(parts), p


def _imports(name: str, path: Path) -> set[str]:
    tree = ast.parse(path.read_text())
    out = set()
    is_pkg = path.name == "__init__.py"
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = name.split(".")
                base = base[: len(base) - node.level + (1 if is_pkg else 0)]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module
            out.add(mod)
            out.update(f"{mod}.{a.name}" for a in node.names)  # "from pkg import module"
    return out


MODULES = dict(_modules())
GRAPH = {m: _imports(m, p) for m, p in MODULES.items()}


def _under(mod: str, prefix: str) -> bool:
    return mod == prefix or mod.startswith(prefix + ".")


@pytest.mark.parametrize("importer, forbidden", FORBIDDEN)
def test_arrows_run_down(importer, forbidden):
    bad = [(m, i) for m, imps in GRAPH.items() if _under(m, importer)
           for i in imps for f in forbidden if _under(i, f)]
    assert not bad, bad


def test_no_import_circles():
    edges = defaultdict(set)
    for m, imps in GRAPH.items():
        for i in imps:
            if i in MODULES and i != m and not _under(m, i):  # a package's own __init__ does not count
                edges[m].add(i)
    seen, stack, cycles = set(), [], []

    def visit(m):
        if m in stack:
            cycles.append(stack[stack.index(m):] + [m])
            return
        if m in seen:
            return
        seen.add(m)
        stack.append(m)
        for n in sorted(edges[m]):
            visit(n)
        stack.pop()

    for m in sorted(MODULES):
        visit(m)
    assert not cycles, cycles


def test_functions_and_classes_stay_small():
    big = []
    for m, p in MODULES.items():
        for node in ast.walk(ast.parse(p.read_text())):
            lines = getattr(node, "end_lineno", 0) - getattr(node, "lineno", 0) + 1
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)) and lines > MAX_FUNCTION_LINES:
                big.append(f"{m}.{node.name}: {lines} lines")
            elif isinstance(node, ast.ClassDef) and lines > MAX_CLASS_LINES:
                doc = ast.get_docstring(node) or ""
                if "size:" not in doc.lower():  # the reason, stated at the top of the class
                    big.append(f"{m}.{node.name}: {lines} lines")
    assert not big, big


def test_the_map_names_only_files_that_exist():
    text = (ROOT / "README.md").read_text()
    block = text[text.index("## Map of the code"):text.index("## Benchmark")]
    named = {w for w in block.split() if w.endswith((".py", "/")) and not w.startswith(("http", "usv/"))}
    here = {p.relative_to(ROOT).as_posix() for p in ROOT.rglob("*") if ".git" not in p.parts}
    missing = [w for w in named if not any(h.endswith(w.rstrip("/")) for h in here)]
    assert not missing, missing
