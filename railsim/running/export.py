"""A run as a table of time series: one row per output time, for CSV files and data frames.

In: a :class:`~railsim.running.result.SimulationResult` (computed, or loaded
from its NetCDF file).
Out: :func:`time_series` — the columns ``time`` [s], the states, the output
channels (when the result holds them) and, for a run on a stored track
table, the track under the car body's centre (``track_distance`` [m] and
the table's channels ``alignment``, ``level``, ``cross_level``,
``curvature``, ``cant``), each with its SI unit and description;
:func:`write_csv` — those columns as CSV (``name [unit]`` header, values
printed exactly: the shortest text that reads back as the same float64),
written atomically or to a stream.

The track columns are the stored table at s = start + V t (the car body's
centre, :mod:`railsim.model.track_input`), linearly interpolated between its
grid points; the compiled model reads the same table per wheelset, at the
wheelset's own position, with a cubic (the output channels ``y_t1``, ...
are those inputs).
"""

from __future__ import annotations

import os
import sys
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import TextIO

import numpy as np

from railsim.errors import InputError, UnknownNameError, did_you_mean
from railsim.running.result import SimulationResult

#: Rows formatted and written at a time (bounds the memory of a long run's text).
CHUNK_ROWS = 2000


@dataclass(frozen=True)
class Column:
    """One column of the table.

    Attributes
    ----------
    name : str
        The state, output channel or track channel (``time`` for the first).
    unit : str
        SI unit ("" when unknown).
    description : str
        What it is (the ``long_name`` of its variable).
    kind : str
        ``time``, ``state``, ``output`` or ``track``.
    values : numpy.ndarray
        float64, one per output time.
    """

    name: str
    unit: str
    description: str
    kind: str
    values: np.ndarray

    @property
    def header(self) -> str:
        """The CSV header of the column: ``y_w1 [m]`` (the name alone when the unit is unknown)."""
        return f"{self.name} [{self.unit}]" if self.unit else self.name


def time_series(result: SimulationResult, columns: Iterable[str] | None = None) -> list[Column]:
    """The time series of a run: ``time``, then the states, the output channels and the track channels.

    Parameters
    ----------
    result : SimulationResult
        The run (its output channels are those it holds: computed, or loaded
        from a file written with ``outputs=True``; none are computed here).
    columns : iterable of str, optional
        Only these columns, in this order, after ``time`` (which is always
        first; naming it again is allowed). Default: all.

    Returns
    -------
    list of Column
        Each with one value per output time (float64, SI units).

    Raises
    ------
    UnknownNameError
        A name in ``columns`` that the run does not have (the nearest names are suggested).
    InputError
        A name in ``columns`` twice, or two columns of one name in the run.
    """
    # the file's own layout (SimulationResult.to_xarray): its variables over time, in its order
    ds = result.to_xarray(outputs=result.y is not None)
    table = [Column("time", "s", "time", "time", np.asarray(ds["time"].values, dtype=float))]
    for name, v in ds.data_vars.items():
        if v.dims == ("time",):
            attrs = v.attrs
            values = np.asarray(v.values, dtype=float)
            table.append(
                Column(str(name), str(attrs.get("units", "")), str(attrs.get("long_name", "")), attrs["kind"], values)
            )
    by_name = {c.name: c for c in table}  # unique: to_xarray refuses two variables of one name
    if columns is None:
        return table
    wanted = [str(c).strip() for c in columns]
    seen: set[str] = set()
    for name in wanted:
        if name not in by_name and name in result.params:
            unit = result.param_info.get(name, {}).get("unit", "")
            value = f"{result.params[name]:.6g} {unit}".strip()
            raise UnknownNameError(f"no column {name!r}: {name} is a parameter of the run ({value}), not a time series")
        if name not in by_name:
            hint = did_you_mean(name, by_name)
            raise UnknownNameError(f"no column {name!r} in this run{f' ({hint})' if hint else ''}")
        if name in seen:
            raise InputError(f"column {name!r} is named twice")
        seen.add(name)
    return [table[0], *(by_name[name] for name in wanted if name != "time")]


def write_rows(columns: list[Column], stream: TextIO) -> int:
    """Write ``columns`` as CSV to ``stream``: a header line, then one line per output time.

    Values are ``repr`` of the float64 (the shortest text that reads back as
    the same number; ``nan``, ``inf`` and ``-inf`` for the non-finite).

    Returns
    -------
    int
        The number of data rows written.
    """
    stream.write(",".join(_quoted(c.header) for c in columns) + "\n")
    matrix = np.column_stack([c.values for c in columns])
    for start in range(0, matrix.shape[0], CHUNK_ROWS):
        block = matrix[start : start + CHUNK_ROWS].tolist()
        stream.write("".join(",".join(map(repr, row)) + "\n" for row in block))
    return matrix.shape[0]


def write_csv(
    result: SimulationResult, target: str | os.PathLike | TextIO, columns: Iterable[str] | None = None
) -> int:
    """Write the time series of a run (:func:`time_series`) as CSV.

    Parameters
    ----------
    result : SimulationResult
        The run.
    target : path, ``"-"`` or text stream
        See :func:`write_table`.
    columns : iterable of str, optional
        See :func:`time_series`.

    Returns
    -------
    int
        The number of data rows (one per output time).

    Raises
    ------
    UnknownNameError, InputError
        See :func:`time_series` (raised before anything is written).
    OSError
        The file could not be written; the message names it.
    """
    return write_table(time_series(result, columns), target)


def write_table(table: list[Column], target: str | os.PathLike | TextIO) -> int:
    """Write columns (:func:`time_series`) as CSV (:func:`write_rows`) to a file, standard output or a stream.

    Parameters
    ----------
    table : list of Column
        The columns, ``time`` first.
    target : path, ``"-"`` or text stream
        A file, written atomically (a temporary file renamed over it, nothing
        left behind on failure); ``"-"`` for standard output; or an open text
        stream.

    Returns
    -------
    int
        The number of data rows.

    Raises
    ------
    OSError
        The file could not be written; the message names it.
    """
    from railsim.atomic import atomic_write

    if isinstance(target, str) and target == "-":
        return write_rows(table, sys.stdout)
    if hasattr(target, "write"):
        return write_rows(table, target)
    rows = {"n": 0}

    def write(tmp: Path) -> None:
        with open(tmp, "w", encoding="utf-8", newline="") as f:
            rows["n"] = write_rows(table, f)

    atomic_write(Path(target), write)
    return rows["n"]


def _quoted(text: str) -> str:
    """A CSV field: quoted when it holds a comma, a quote or a line break."""
    if any(ch in text for ch in ',"\n\r'):
        return '"' + text.replace('"', '""') + '"'
    return text
