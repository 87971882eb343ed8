"""The one loader for every run file distswarm writes (:func:`load`)."""

from __future__ import annotations

from pathlib import Path

from .._version import __version__
from ..errors import ParameterError
from ..records import RecordedRun, _parse_format

__all__ = ["FORMATS", "load"]

#: Every format distswarm writes, by name.
FORMATS = (
    "distswarm-run",
    "distswarm-unicycle",
    "distswarm-large",
    "distswarm-localization",
    "distswarm-navigation",
    "distswarm-baseline",
)


def _reader(name: str) -> type[RecordedRun]:
    """The run kind that reads format ``name`` (imported on demand: a large run's needs Numba)."""
    if name == "distswarm-run":
        from .result import SimulationResult as cls
    elif name == "distswarm-unicycle":
        from .unicycle import UnicycleResult as cls
    elif name == "distswarm-large":
        from .large import LargeRunResult as cls
    elif name == "distswarm-localization":
        from .localization import LocalizationResult as cls
    elif name == "distswarm-navigation":
        from .navigation import NavigationRun as cls
    elif name == "distswarm-baseline":
        from .baselines import BaselineRun as cls
    else:
        raise KeyError(name)
    return cls


def _supported() -> str:
    return ", ".join(_reader(name)._reads() for name in FORMATS)


def load(path) -> RecordedRun:
    """Open any run file distswarm writes, of this or an earlier format version.

    Dispatches on the file's ``format`` attribute (``distswarm-<kind>/<version>``)
    to the run kind that reads it.

    Parameters
    ----------
    path : str or Path
        The run file (netCDF-4), e.g. one written by a run's ``save``.

    Returns
    -------
    RecordedRun
        A :class:`~distswarm.sim.SimulationResult`,
        :class:`~distswarm.sim.UnicycleResult`, ... as the file holds.

    Raises
    ------
    ParameterError
        If the file is missing, not netCDF-4, of another format or of a newer
        version (the message names what was found and what this release reads).

    Examples
    --------
    >>> import os, tempfile
    >>> import distswarm as ds
    >>> res = ds.simulate(ds.Aggregation(r=1.0, s=1.2), ds.lattice(4, spacing=1.1),
    ...                   method="discrete", t_final=1.0)
    >>> with tempfile.TemporaryDirectory() as folder:
    ...     saved = res.save(os.path.join(folder, "run.nc"))
    ...     back = ds.load(saved)
    ...     print(type(back).__name__, back.format, back.status)
    ...     print(bool((back.positions == res.positions).all()))
    SimulationResult distswarm-run/2 final_time
    True
    """
    from .._io import read_netcdf

    path = Path(path)
    if path.is_dir():
        raise ParameterError(f"{path} is a folder, not a run file (a run file is its run.nc)")
    if not path.is_file():
        raise ParameterError(f"no such file: {path}")
    try:
        ds = read_netcdf(path)
    except (OSError, ValueError) as exc:
        raise ParameterError(
            f"{path} is not a netCDF-4 run file ({type(exc).__name__}: {exc}); distswarm "
            f"{__version__} reads {_supported()}"
        ) from None
    name, _ = _parse_format(ds.attrs.get("format"), path, _supported())
    if name not in FORMATS:
        raise ParameterError(
            f"{path} is not a distswarm run file (format={ds.attrs['format']!r}); distswarm "
            f"{__version__} reads {_supported()}"
        )
    return _reader(name).from_dataset(ds, source=path)
