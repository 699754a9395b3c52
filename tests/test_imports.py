"""No function-level import dodges an import cycle (or hides a layering problem).

The rule, checked with ``ast`` over every ``.py`` file of ``components/``, ``edtsim/``,
``fmus/``, ``ros2_nodes/`` and ``edtwire/`` (when present):

* An ``import`` / ``from … import`` statement inside a function (at any depth) that names a
  **first-party** module (``components``, ``edtsim``, ``fmus``, ``ros2_nodes``, ``edtwire``, or
  a relative import) is allowed only in ``edtsim/commands/*.py`` — the command modules load
  their heavy implementation lazily so that ``edtsim --help`` stays fast — and only with a
  trailing ``# lazy: <reason>`` comment on the statement.  Everywhere else a first-party
  import belongs at module level; if that makes a cycle, the shared names move to a leaf
  module instead.
* A function-level import of a third-party or standard-library module is not checked here
  (optional heavy dependencies — rclpy, matplotlib, dask, pandas — are imported where they
  are needed); ``if TYPE_CHECKING:`` blocks and ``if __name__ == "__main__":`` blocks are
  module level.

``import_module`` calls with a literal first-party name inside functions count as imports too
(a string does not get around the rule).
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("components", "edtsim", "fmus", "ros2_nodes", "edtwire")
LAZY_ALLOWED = ROOT / "edtsim" / "commands"
MARKER = re.compile(r"#\s*lazy:\s*\S")


def _first_party(name: str) -> bool:
    return name.split(".")[0] in PACKAGES


def _imported(node: ast.AST) -> list[str]:
    """First-party module names a statement (or import_module call) imports; [] if none."""
    if isinstance(node, ast.Import):
        return [a.name for a in node.names if _first_party(a.name)]
    if isinstance(node, ast.ImportFrom):
        if node.level:
            return ["." * node.level + (node.module or "")]
        return [node.module] if node.module and _first_party(node.module) else []
    if isinstance(node, ast.Call):
        fn = node.func
        name = fn.attr if isinstance(fn, ast.Attribute) else getattr(fn, "id", "")
        if name == "import_module" and node.args and isinstance(node.args[0], ast.Constant):
            arg = node.args[0].value
            if isinstance(arg, str) and _first_party(arg):
                return [arg]
    return []


def function_level_imports(path: Path) -> list[tuple[int, str, bool]]:
    """(line, module, has ``# lazy:`` marker) of every first-party import inside a function."""
    text = path.read_text(encoding="utf-8")
    lines = text.splitlines()
    found: list[tuple[int, str, bool]] = []

    def walk(node: ast.AST, in_function: bool) -> None:
        for child in ast.iter_child_nodes(node):
            inside = in_function or isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda))
            if in_function:
                for module in _imported(child):
                    stmt = lines[child.lineno - 1 : child.end_lineno]
                    found.append((child.lineno, module, any(MARKER.search(line) for line in stmt)))
            walk(child, inside)

    walk(ast.parse(text, filename=str(path)), False)
    return found


def _sources() -> list[Path]:
    return sorted(p for pkg in PACKAGES if (ROOT / pkg).is_dir() for p in (ROOT / pkg).rglob("*.py"))


def offences(paths: list[Path], lazy_dir: Path = LAZY_ALLOWED) -> list[str]:
    out = []
    for path in paths:
        lazy_ok = lazy_dir in path.parents
        for line, module, marked in function_level_imports(path):
            shown = path.relative_to(ROOT) if ROOT in path.parents else path
            where = f"{shown}:{line}: {module}"
            if not lazy_ok:
                out.append(f"{where} — first-party import inside a function (move it to module level)")
            elif not marked:
                out.append(f"{where} — lazy import in a command without a '# lazy: <reason>' comment")
    return out


def test_no_function_level_first_party_imports() -> None:
    sources = _sources()
    assert len(sources) > 50, "the scan found too few source files"
    problems = offences(sources)
    assert not problems, "\n".join(problems)


def test_the_scan_catches_each_kind_of_offence(tmp_path: Path) -> None:
    """The rule itself: a hidden import is caught outside commands/, an unmarked one inside."""
    module = tmp_path / "mod.py"
    module.write_text(
        "from __future__ import annotations\n"
        "import json\n"
        "from typing import TYPE_CHECKING\n"
        "if TYPE_CHECKING:\n"
        "    from edtsim.scenario import Scenario\n"
        "def f():\n"
        "    import numpy\n"
        "    from edtsim.runner import run_scenario\n"
        "    def g():\n"
        "        import components.registry  # lazy: start-up\n"
        "    return importlib.import_module('edtsim.sweep')\n"
        "class C:\n"
        "    def m(self):\n"
        "        from . import sibling\n"
    )
    assert function_level_imports(module) == [
        (8, "edtsim.runner", False),
        (10, "components.registry", True),
        (11, "edtsim.sweep", False),
        (14, ".", False),
    ]
    outside = offences([module])
    assert len(outside) == 4 and all("inside a function" in o for o in outside)
    # the same file as a command module: only the marked import is accepted
    inside = offences([module], lazy_dir=tmp_path)
    assert [o.split(":")[1] for o in inside] == ["8", "11", "14"]
    assert all("without a '# lazy: <reason>'" in o for o in inside)


def test_lazy_imports_in_commands_are_marked() -> None:
    """Every lazy import of a command module carries its reason (and there are some: the CLI uses them)."""
    found = [
        (p, line, marked)
        for p in sorted(LAZY_ALLOWED.glob("*.py"))
        for line, _, marked in function_level_imports(p)
    ]
    assert found, "edtsim/commands/ imports nothing lazily: the start-up-time rule is untested"
    assert all(marked for _, _, marked in found)
