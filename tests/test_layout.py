"""The package's shape: no import cycles, light commands stay light, each truth defined once."""

import ast
import re
import subprocess
import sys
from pathlib import Path

PKG = Path(__file__).resolve().parents[1] / "fspgen"


def _imports(tree: ast.AST):
    """Every import statement of a module, at any depth, but those under ``if TYPE_CHECKING:`` (never run)."""
    for node in ast.iter_child_nodes(tree):
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            continue
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            yield node
        else:
            yield from _imports(node)


def _module_imports() -> dict[str, set[str]]:
    mods = {}
    for p in PKG.rglob("*.py"):
        name = ".".join(p.relative_to(PKG.parent).with_suffix("").parts).removesuffix(".__init__")
        mods[name] = p
    graph: dict[str, set[str]] = {m: set() for m in mods}
    for name, p in mods.items():
        package = name if p.name == "__init__.py" else name.rsplit(".", 1)[0]
        for node in _imports(ast.parse(p.read_text())):  # function-level imports too: a lazy cycle is a cycle
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                if node.level:
                    parts = package.split(".")
                    base = ".".join(parts[: len(parts) - node.level + 1] + ([node.module] if node.module else []))
                else:
                    base = node.module or ""
                targets = [f"{base}.{a.name}" for a in node.names] + ([base] if node.module else [])
            else:
                continue
            graph[name] |= {t for t in targets if t in mods and t != name and not name.startswith(t + ".")}
    return graph


def test_no_import_cycles():
    graph, state, cycles = _module_imports(), {}, []

    def visit(m, path):
        state[m] = "open"
        for n in graph[m]:
            if state.get(n) == "open":
                cycles.append(path[path.index(n):] + [n])
            elif n not in state:
                visit(n, path + [n])
        state[m] = "done"

    for m in graph:
        if m not in state:
            visit(m, [m])
    assert not cycles, cycles


def test_show_and_export_do_not_import_torch(tmp_path):
    code = ("import sys; from fspgen.cli import main; main(sys.argv[1:]); "
            "print('TORCH' if 'torch' in sys.modules else 'NO-TORCH', 'BOX2D' if 'Box2D' in sys.modules else '')")
    policy = str(PKG.parent / "exports/hand_gait_2/policy.json")
    for args in (["show", policy], ["export", "--lang", "c", policy, "-o", str(tmp_path)]):
        r = subprocess.run([sys.executable, "-c", code, *args], capture_output=True, text=True)
        assert r.returncode == 0, r.stderr
        assert r.stdout.strip().splitlines()[-1].startswith("NO-TORCH"), r.stdout[-200:]


def test_layout_numbers_live_in_the_spec():
    pattern = re.compile(r"15 \+ 5|5 \+ 5 \*|% 60\b|max_steps=1000")
    hits = [f"{p}:{i}" for p in PKG.rglob("*") if p.suffix in (".py", ".j2") and p.name != "spec.py"
            for i, line in enumerate(p.read_text().splitlines(), 1) if pattern.search(line)]
    assert not hits, hits


def test_modules_and_functions_stay_small():
    """One job per module, one thought per function: no file of the package over 400 lines, no function
    over 60 (split the phase, the command or the template context instead)."""
    long_files = [f"{p} ({n})" for p in PKG.rglob("*.py") if (n := len(p.read_text().splitlines())) > 400]
    long_functions = [f"{p}:{node.name} ({node.end_lineno - node.lineno + 1})" for p in PKG.rglob("*.py")
                      for node in ast.walk(ast.parse(p.read_text()))
                      if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef))
                      and node.end_lineno - node.lineno + 1 > 60]
    assert not long_files and not long_functions, long_files + long_functions
