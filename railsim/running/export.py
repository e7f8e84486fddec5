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

import difflib
import os
import sys
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import TextIO

import numpy as np

from railsim.errors import InputError, UnknownNameError
from railsim.running.result import (
    SPEED_PARAM,
    TRACK_COORD,
    TRACK_VARIABLES,
    SimulationResult,
    track_under_car_body,
)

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
    n = result.t.size
    table = [Column("time", "s", "time", "time", np.asarray(result.t, dtype=float))]
    units = result.state_units if len(result.state_units) == len(result.state_names) else [""] * len(result.state_names)
    for k, (name, desc) in enumerate(zip(result.state_names, result.describe_states(), strict=True)):
        table.append(Column(name, units[k], desc, "state", np.asarray(result.x[:, k], dtype=float)))
    if result.y is not None:
        for j, name in enumerate(result.output_names):
            desc = result.output_descriptions[j] if j < len(result.output_descriptions) else ""
            unit = result.output_units[j] if j < len(result.output_units) else ""
            table.append(Column(name, unit, desc, "output", np.asarray(result.y[:, j], dtype=float)))
    table += _track_columns(result)
    by_name: dict[str, Column] = {}
    for c in table:
        if c.name in by_name:
            raise InputError(f"the run has two columns named {c.name!r} ({by_name[c.name].kind} and {c.kind})")
        if c.values.shape != (n,):
            raise InputError(f"column {c.name!r} has {c.values.shape} values for {n} output times")
        by_name[c.name] = c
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
            near = difflib.get_close_matches(name, list(by_name), n=3, cutoff=0.6)
            hint = f" (did you mean {' or '.join(near)}?)" if near else ""
            raise UnknownNameError(f"no column {name!r} in this run{hint}")
        if name in seen:
            raise InputError(f"column {name!r} is named twice")
        seen.add(name)
    return [table[0], *(by_name[name] for name in wanted if name != "time")]


def _track_columns(result: SimulationResult) -> list[Column]:
    """The track under the car body's centre at every output time (none on the ideal track or without V)."""
    track = result.track
    if track is None or SPEED_PARAM not in result.params:
        return []
    series = track_under_car_body(track, result.t, float(result.params[SPEED_PARAM]))
    distance = series[TRACK_COORD]
    out = [Column(TRACK_COORD, "m", "track distance of the car body's centre, start + V t", "track", distance)]
    for name, (unit, desc) in TRACK_VARIABLES.items():
        out.append(Column(name, unit, f"{desc}, under the car body's centre", "track", series[name]))
    return out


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
