"""Atomic file writes: a file appears whole or not at all."""

from __future__ import annotations

import json
import os
import tempfile
from collections.abc import Callable
from pathlib import Path

__all__ = [
    "atomic_write",
    "json_text",
    "read_netcdf",
    "strict_json",
    "write_json",
    "write_netcdf",
    "write_text",
]


def _read_umask() -> int:
    mask = os.umask(0)  # the only portable way to read it; done once, at import
    os.umask(mask)
    return mask


_UMASK = _read_umask()


def _file_mode() -> int:
    """The mode a new file gets under the umask (0666 & ~umask), as read at import.

    Read once: reading it means setting it, which would race other threads.
    """
    return 0o666 & ~_UMASK


def atomic_write(path, writer: Callable[[str], None]) -> Path:
    """Call ``writer(tmp_path)`` and move the temporary file onto ``path``.

    The temporary file lives in the destination folder, so :func:`os.replace`
    is an atomic rename; on any error it is removed and ``path`` is untouched.
    The file gets the mode a plain ``open`` would give it (the user's umask),
    not the temporary file's 0600.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    try:
        writer(tmp)
        os.chmod(tmp, _file_mode())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def write_text(path, text: str) -> Path:
    """Write ``text`` (UTF-8) atomically."""
    return atomic_write(path, lambda tmp: Path(tmp).write_text(text, encoding="utf-8"))


def strict_json(obj):
    """``obj`` with every non-finite float (NaN, and ±inf) as None.

    JSON has no NaN; strict parsers refuse Python's ``NaN`` token, so every JSON
    distswarm writes holds ``null`` where a number is missing.
    """
    import math

    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: strict_json(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [strict_json(v) for v in obj]
    if hasattr(obj, "tolist") and hasattr(obj, "dtype"):  # a NumPy scalar or array
        return strict_json(obj.tolist())
    return obj


def json_text(obj) -> str:
    """Indented, strict JSON (missing numbers as null, see :func:`strict_json`)."""
    return json.dumps(strict_json(obj), indent=2, allow_nan=False)


def write_json(path, obj) -> Path:
    """Write ``obj`` as indented, strict JSON atomically (NaN written as null)."""
    return write_text(path, json_text(obj) + "\n")


def write_netcdf(path, ds) -> Path:
    """Write an :class:`xarray.Dataset` as netCDF-4 (h5netcdf) atomically."""
    return atomic_write(path, lambda tmp: ds.to_netcdf(tmp, engine="h5netcdf"))


def read_netcdf(path):
    """Read a netCDF-4 file fully into memory and close it (an :class:`xarray.Dataset`)."""
    import xarray as xr

    with xr.open_dataset(path, engine="h5netcdf") as ds:
        return ds.load()
