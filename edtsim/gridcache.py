"""Persistent, content-addressed cache of the environment's day grids (PyIRI, NRLMSIS nodes).

:mod:`components.models.daygrid` builds the grid nodes a run needs and hands them to a
*grid store* (``get(key)`` / ``put(key, payload)``); this module is that store on disk, so a
second run of the same dates — or the next point of a sweep, in another process — reads the
nodes instead of calling PyIRI/pymsis again. Results are bit-identical with and without it
(a node value is a deterministic function of its key; a file adds nodes, it never changes one).

* Location: ``$EDTSIM_GRID_CACHE`` if it names a folder, else ``$XDG_CACHE_HOME/edtsim/grids``
  (default ``~/.cache/edtsim/grids``). ``EDTSIM_GRID_CACHE=off`` (or ``0``, ``none``,
  ``false``) disables it. Read at every access, so a test may point it elsewhere at any time.
* Key: SHA-256 of the grid's key (model kind and inputs, lattice steps, log flag, day, band —
  :meth:`components.models.daygrid.DailyGridModel.store_key`) together with the versions of
  PyIRI, pymsis and numpy and :data:`FORMAT`. The file ``<sha256>.npz`` holds the node keys and
  values, the key text and a SHA-256 of the arrays; a file that does not load, whose key text
  differs or whose checksum fails is ignored (and replaced by the next write).
* Concurrent writers: each write merges the nodes already on disk with its own, writes a
  temporary file in the same folder and renames it over the target (atomic on POSIX): a
  reader sees the old or the new file, never a partial one; a racing writer may drop the other
  one's new nodes, which are then simply built again.
* Bounded size: ``$EDTSIM_GRID_CACHE_MAX_MB`` (default 512 MB); beyond it the least recently
  written files are deleted. ``edtsim cache info|clear`` shows and empties the folder.
"""

from __future__ import annotations

import hashlib
import os
import re
import sys
import tempfile
import zipfile
from functools import cache
from pathlib import Path
from typing import Any

import numpy as np

from components.models import daygrid

#: layout of the files (part of every key)
FORMAT = 1
DEFAULT_MAX_MB = 512.0
_OFF = {"off", "0", "none", "false", "no"}


def cache_dir() -> Path | None:
    """The cache folder, or None when the cache is disabled (``EDTSIM_GRID_CACHE=off``)."""
    setting = os.environ.get("EDTSIM_GRID_CACHE", "").strip()
    if setting.lower() in _OFF:
        return None
    if setting:
        return Path(setting).expanduser()
    base = os.environ.get("XDG_CACHE_HOME", "").strip() or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "edtsim" / "grids"


def max_bytes() -> int:
    """Size bound of the folder (bytes), from ``EDTSIM_GRID_CACHE_MAX_MB``."""
    raw = os.environ.get("EDTSIM_GRID_CACHE_MAX_MB", "").strip()
    try:
        mb = float(raw) if raw else DEFAULT_MAX_MB
    except ValueError as exc:
        raise ValueError(f"EDTSIM_GRID_CACHE_MAX_MB = {raw!r} must be a number of megabytes (> 0)") from exc
    if not mb > 0.0:
        raise ValueError(f"EDTSIM_GRID_CACHE_MAX_MB = {raw!r} must be > 0")
    return int(mb * 1e6)


@cache
def library_versions() -> tuple[tuple[str, str], ...]:
    """Versions of the libraries that compute the grids (part of every key)."""
    return tuple((name, distribution_version(name) or "absent") for name in ("PyIRI", "pymsis", "numpy"))


def distribution_version(name: str) -> str | None:
    """The installed version of distribution ``name`` (None: not installed), as
    ``importlib.metadata.version`` gives it: the ``Version`` of the first ``<name>-*.dist-info``
    on ``sys.path``.  Read here directly because importing :mod:`importlib.metadata` (and the
    :mod:`email` parser it loads) costs ≈ 25 ms of every run's start, a run that finds its grids
    in the cache imports neither PyIRI nor pymsis, and the key needs only this line; any other
    installation layout (``.egg-info``, zip imports) is left to :mod:`importlib.metadata`."""
    wanted = re.sub(r"[-_.]+", "_", name).lower()
    for entry in sys.path:
        try:
            names = os.listdir(entry or ".")
        except OSError:
            continue
        for d in names:
            if d.endswith(".dist-info") and re.sub(r"[-_.]+", "_", d.partition("-")[0]).lower() == wanted:
                found = _metadata_version(Path(entry or ".") / d / "METADATA")
                if found is not None:
                    return found
    from importlib.metadata import PackageNotFoundError, version  # lazy: the uncommon layouts

    try:
        return version(name)
    except PackageNotFoundError:
        return None


def _metadata_version(path: Path) -> str | None:
    """The ``Version:`` header of a core-metadata file (headers end at the first empty line)."""
    try:
        with open(path, encoding="utf-8") as f:
            for line in f:
                if not line.strip():
                    break
                key, _, value = line.partition(":")
                if key.strip().lower() == "version":
                    return value.strip()
    except OSError:
        return None
    return None


def key_text(key: tuple) -> str:
    """The text hashed for a grid key (repr round-trips floats exactly)."""
    return repr((FORMAT, library_versions(), key))


def _checksum(keys: np.ndarray, values: np.ndarray) -> str:
    h = hashlib.sha256()
    h.update(np.ascontiguousarray(keys, dtype=np.int64).tobytes())
    h.update(np.ascontiguousarray(values, dtype=np.float64).tobytes())
    return h.hexdigest()


class DiskGridStore:
    """The grid store of :mod:`components.models.daygrid` on disk (see the module docstring)."""

    def path_for(self, key: tuple, folder: Path) -> Path:
        return folder / (hashlib.sha256(key_text(key).encode()).hexdigest() + ".npz")

    def get(self, key: tuple) -> dict[str, np.ndarray] | None:
        folder = cache_dir()
        return None if folder is None else self._read(self.path_for(key, folder), key)

    def _read(self, path: Path, key: tuple) -> dict[str, np.ndarray] | None:
        try:
            with np.load(path, allow_pickle=False) as f:
                keys, values = f["keys"], f["values"]
                ok = str(f["key"]) == key_text(key) and str(f["checksum"]) == _checksum(keys, values)
        except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile):  # absent, damaged, wrong fields
            return None
        return {"keys": keys, "values": values} if ok else None

    def put(self, key: tuple, payload: dict[str, np.ndarray]) -> None:
        folder = cache_dir()
        if folder is None:
            return
        path = self.path_for(key, folder)
        keys = np.asarray(payload["keys"], dtype=np.int64)
        values = np.asarray(payload["values"], dtype=np.float64)
        old = self._read(path, key)
        if old is not None and old["values"].shape[1:] == values.shape[1:]:
            extra = ~np.isin(old["keys"], keys)
            keys = np.concatenate([keys, old["keys"][extra]])
            values = np.concatenate([values, old["values"][extra]])
        try:
            folder.mkdir(parents=True, exist_ok=True)
            fd, tmp = tempfile.mkstemp(dir=folder, prefix=".tmp-", suffix=".npz")
            try:
                with os.fdopen(fd, "wb") as f:
                    np.savez(f, keys=keys, values=values, key=key_text(key), checksum=_checksum(keys, values))
                os.replace(tmp, path)
            except BaseException:
                Path(tmp).unlink(missing_ok=True)
                raise
            self.trim(folder)
        except OSError:
            return  # a read-only or full disk: run without persisting

    def trim(self, folder: Path) -> None:
        """Delete the least recently written files until the folder is within :func:`max_bytes`."""
        files = []
        for entry in os.scandir(folder):
            if entry.name.endswith(".npz") and not entry.name.startswith(".tmp-"):
                try:
                    st = entry.stat()
                except FileNotFoundError:
                    continue
                files.append((st.st_mtime, st.st_size, entry.path))
        total = sum(size for _, size, _ in files)
        limit = max_bytes()
        for _, size, path in sorted(files):
            if total <= limit:
                break
            Path(path).unlink(missing_ok=True)
            total -= size


def info() -> dict[str, Any]:
    """Folder, number of files, total size and bound of the cache."""
    folder = cache_dir()
    files = [p for p in folder.glob("*.npz") if not p.name.startswith(".tmp-")] if folder and folder.is_dir() else []
    return {
        "folder": None if folder is None else str(folder),
        "enabled": folder is not None,
        "files": len(files),
        "bytes": sum(p.stat().st_size for p in files),
        "max_bytes": max_bytes(),
        "libraries": dict(library_versions()),
    }


def clear() -> int:
    """Delete every cached grid file (and stale temporary files); returns the number of grid files deleted."""
    folder = cache_dir()
    if folder is None or not folder.is_dir():
        return 0
    n = 0
    for p in folder.glob("*.npz"):
        p.unlink(missing_ok=True)
        n += 0 if p.name.startswith(".tmp-") else 1
    return n


def install() -> None:
    """Install the disk store in :mod:`components.models.daygrid` (once per process)."""
    if not isinstance(daygrid.grid_store(), DiskGridStore):
        daygrid.set_grid_store(DiskGridStore())
