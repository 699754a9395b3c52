"""docs/model-notes.md documents every FLAG the code exposes, and the repository stands alone.

* Every signal declared with ``flag="…"`` in a component has a row in the FLAG table
  (§16) of ``docs/model-notes.md`` that names the parameter, so the document cannot fall
  behind a new or renamed FLAG parameter.
* Every "model-notes §N" cited in the code and docs is a section of that page.
* No file of the repository points to a folder outside it.
"""

from __future__ import annotations

import re
from pathlib import Path

from components.registry import component_classes

REPO = Path(__file__).resolve().parent.parent
NOTES = REPO / "docs" / "model-notes.md"
TEXT_SUFFIXES = {".py", ".md", ".yaml", ".yml", ".toml", ".cfg", ".txt", ".ini", ".sh"}
SKIP_DIRS = {"runs", "fmus-build", "build", "dist", "__pycache__"}


def _flag_rows() -> dict[str, str]:
    text = NOTES.read_text(encoding="utf-8")
    table = text[text.index("## 16. All FLAGs") :]
    rows = {}
    for line in table.splitlines():
        if line.startswith("| ") and not line.startswith(("| FLAG", "| ---")):
            rows[line.strip("|").split("|")[0].strip()] = line
    return rows


def _repo_text_files() -> list[Path]:
    files = []
    for path in REPO.rglob("*"):
        rel = path.relative_to(REPO).parts
        if any(p.startswith(".") or p in SKIP_DIRS or p.endswith(".egg-info") for p in rel[:-1]):
            continue
        if path.is_file() and (path.suffix in TEXT_SUFFIXES or path.name == "Makefile"):
            files.append(path)
    return files


def test_every_flag_parameter_is_in_the_flag_table() -> None:
    rows = _flag_rows()
    missing = []
    for component, cls in component_classes().items():
        for sig in cls.SIGNALS:
            if not sig.flag:
                continue
            row = rows.get(sig.flag, "")
            if f"`{component}.{sig.name}`" not in row and f"`{sig.name}`" not in row:
                missing.append(f"{component}.{sig.name} (FLAG {sig.flag})")
    assert not missing, f"docs/model-notes.md §16 does not name these FLAG parameters: {missing}"


def test_cited_model_notes_sections_exist() -> None:
    headings = set(re.findall(r"^##+ (\d+(?:\.\d+)?)\.? ", NOTES.read_text(encoding="utf-8"), flags=re.M))
    cited = set()
    for path in _repo_text_files():
        for ref in re.findall(r"model-notes(?:\.md)? §(\d+(?:\.\d+)?(?:/\d+(?:\.\d+)?)*)", path.read_text("utf-8")):
            cited.update(ref.split("/"))
    assert cited, "no 'model-notes §N' citation found: the scan is broken"
    assert cited <= headings, f"cited sections missing from docs/model-notes.md: {sorted(cited - headings)}"


def test_the_repository_points_nowhere_outside_itself() -> None:
    pattern = re.compile(r"\.\./shared|shared/spec")
    offenders = [
        f"{path.relative_to(REPO)}:{n}"
        for path in _repo_text_files()
        if path.resolve() != Path(__file__).resolve()
        for n, line in enumerate(path.read_text(encoding="utf-8", errors="replace").splitlines(), 1)
        if pattern.search(line)
    ]
    assert not offenders, f"references outside the repository: {offenders}"
