"""Stage results on disk, keyed by a hash of their inputs (resumable campaigns).

A stage result lives in ``DIR/stages/<stage>/<key>/``: an ``arrays.npz`` and a
``result.json`` written last. Both go through a temporary file and :func:`os.replace`,
so a killed run never leaves a result that looks complete: a stage is done exactly
when its ``result.json`` exists. The key hashes the stage's inputs, the sloshlab
version and the stage's code identity (the source of the campaign modules), so a
changed input or a changed stage recomputes, and nothing else does.
"""

from __future__ import annotations

import hashlib
import json
import os
import tempfile
from functools import cache
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "Store",
    "atomic_write_bytes",
    "atomic_write_text",
    "file_digest",
    "stage_key",
]


def atomic_write_bytes(path: str | Path, data: bytes) -> Path:
    """Write ``data`` to ``path`` through a temporary file and ``os.replace``."""
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{p.name}.", suffix=".tmp", dir=p.parent)
    try:
        os.fchmod(fd, 0o644)
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        Path(tmp).replace(p)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return p


def atomic_write_text(path: str | Path, text: str) -> Path:
    """Write ``text`` (UTF-8) atomically, see :func:`atomic_write_bytes`."""
    return atomic_write_bytes(path, text.encode())


@cache
def _code_identity() -> str:
    """Hash of the campaign layer's source (the stages' code identity)."""
    import sloshlab

    h = hashlib.sha256(sloshlab.__version__.encode())
    here = Path(__file__).parent
    for name in ("plan.py", "execute.py", "stages.py", "simrobot.py", "store.py"):
        h.update((here / name).read_bytes())
    return h.hexdigest()[:16]


@cache
def _file_digest_cached(path: str, mtime_ns: int, size: int) -> str:
    h = hashlib.sha256()
    with Path(path).open("rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def file_digest(path: str | Path) -> str:
    """SHA-256 of a file's bytes (cached per path, mtime and size)."""
    st = Path(path).stat()
    return _file_digest_cached(str(path), st.st_mtime_ns, st.st_size)


def _jsonable(x: Any) -> Any:
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in sorted(x.items())}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return [_jsonable(v) for v in x.tolist()]
    if isinstance(x, (np.floating, float)):
        return repr(float(x))
    if isinstance(x, (np.integer,)):
        return int(x)
    if isinstance(x, Path):
        return str(x)
    return x


def stage_key(stage: str, inputs: dict[str, Any]) -> str:
    """Hash of a stage's name, inputs and code identity (24 hex digits)."""
    blob = json.dumps(
        {"stage": stage, "code": _code_identity(), "inputs": _jsonable(inputs)},
        sort_keys=True,
    )
    return hashlib.sha256(blob.encode()).hexdigest()[:24]


class Store:
    """The stage results of one output folder.

    Parameters
    ----------
    root : str or Path
        The campaign's output folder; results go under ``root/stages``.
    """

    def __init__(self, root: str | Path) -> None:
        self.root = Path(root) / "stages"
        self.computed: dict[str, int] = {}
        self.reused: dict[str, int] = {}

    def folder(self, stage: str, key: str) -> Path:
        """Return the folder of one stage result."""
        return self.root / stage / key

    def load(
        self,
        stage: str,
        key: str,
        *,
        count: bool = True,
    ) -> tuple[dict[str, Any], dict[str, NDArray[Any]]] | None:
        """Return the stored result ``(meta, arrays)``, or None when it is not complete.

        ``count=False`` reads an earlier stage's arrays without counting a reuse.
        """
        d = self.folder(stage, key)
        meta_path = d / "result.json"
        if not meta_path.is_file():
            return None
        try:
            meta = json.loads(meta_path.read_text())
            arrays: dict[str, NDArray[Any]] = {}
            if meta.get("_arrays"):
                with np.load(d / "arrays.npz") as z:
                    arrays = {k: z[k] for k in z.files}
        except (OSError, ValueError, KeyError):
            return None  # unreadable: recompute
        if count:
            self.reused[stage] = self.reused.get(stage, 0) + 1
        return meta, arrays

    def save(
        self,
        stage: str,
        key: str,
        meta: dict[str, Any],
        arrays: dict[str, NDArray[Any]] | None = None,
    ) -> None:
        """Store a result: the arrays first, then ``result.json`` (atomic renames)."""
        import io

        d = self.folder(stage, key)
        d.mkdir(parents=True, exist_ok=True)
        out = dict(meta)
        out["_arrays"] = bool(arrays)
        if arrays:
            buf = io.BytesIO()
            np.savez(buf, **arrays)  # type: ignore[arg-type]
            atomic_write_bytes(d / "arrays.npz", buf.getvalue())
        atomic_write_text(d / "result.json", json.dumps(out, indent=1, sort_keys=True))
        self.computed[stage] = self.computed.get(stage, 0) + 1
