"""Contact functions from another tool: a tabulated contact as the vehicle's runtime contact table.

In: a text file of contact functions against the wheelset's lateral
displacement y, as another contact program writes them (the paper's
LMA/CHN60 pair exists for many users only in this form, as in its Fig. 7):

- **CSV with named columns and units** (``railsim`` layout).  The first
  non-comment line names the columns, each with its unit in brackets, e.g.
  ``y [mm], r_L [m], r_R [m], delta_L [rad], delta_R [rad], a_L [mm], ...``;
  separators are commas, semicolons, tabs or blanks.  Columns (case-insensitive):

  ============== ============================================= ==========
  name           what                                          units
  ============== ============================================= ==========
  ``y``          wheelset lateral displacement, + to the right m, mm
  ``r_L, r_R``   rolling radii (or ``dr`` = r_R - r_L)     m, mm
  ``delta_L/R``  contact angles, measured from the axle        rad, deg, mrad
  ``phi_w``      wheelset roll, + when the right side goes     rad, mrad
                 down (optional for a symmetric table)
  ``z_w``        axle height, + down, 0 at y = 0 (optional)    m, mm
  ``a_L/R, b_L/R`` Hertz semi-axes, a along the rail           m, mm
  ``A_L/R, B_L/R`` or instead Hertz curvature sums A, B        1/m, 1/mm
  ``N_L/R``      normal load of the semi-axes (optional)       N, kN
  ``C11_L/R`` …  Kalker coefficients C11, C22, C23, C33        1 (optional)
  ``yc_L/R``     lateral position of the contact point from    m, mm
                 the wheelset centre, + outward (optional)
  ============== ============================================= ==========

  A table of **one wheel** uses the names without side (``r``, ``delta``,
  ``a``, ``b``, ``A``, ``B``, ``N``, ``C11``…, ``yc``): they are the right
  wheel's, the one that climbs its flange when y > 0, and the left wheel is
  its mirror image (left(y) = right(-y)): a symmetric pair.  A table of both
  wheels must be mirror-symmetric unless a comment line ``# asymmetric``
  declares otherwise (a measured pair of worn wheels); an asymmetric table
  must give the roll ``phi_w``.  A comment ``# normal_load = 66.15 kN`` gives
  the load of the semi-axes when there is no ``N`` column.

- **DYTSI/RSGEO layout** (``RSGEO_*.dat``, recognised by its quoted column
  header ``"rh(51)" "Normalforce" "DATAN(TANDJA(1,1))" …``): one wheel, SI
  units, columns y, normal force, contact angle, a, b, contact position
  (``BJA(2)+0.75``, from the wheelset centre), rolling radius, c11, c22, c23,
  vertical contact position, penetration.

Out: :class:`TabulatedContact` (the functions of both wheels on a uniform
grid, in the model's conventions) and its :meth:`TabulatedContact.table`,
the runtime :class:`~railsim.contact.tables.ContactTable`.  What the file
does not give is derived, and the table's description says what was:

- the roll and the axle height, by integrating the rigid-contact constraint
  of both wheels from the centred position (:func:`roll_and_height`);
- the semi-axes from the curvature sums (Hertz), scaled from the file's
  normal load to the model's reference load N_0 as N^(1/3);
- Kalker's coefficients from the semi-axis ratio (C33 always, when the file
  has C11–C23 only).

The rolling radii are shifted by one constant so that the centred wheelset
rolls on the model's r_0 (as profile tables are,
:func:`railsim.contact.geometry.geometry_table`); the radius difference and
the angles are the file's.

Errors: every bad file raises :class:`ContactTableError` with one line
naming the file and the column (and the line or the lateral displacement
where it is wrong): a column without unit, an unknown unit or column, a
y that does not increase, a table that does not reach y = 0, values outside
physical ranges (a radius in mm read as m), a two-wheel table that is not
mirror-symmetric without ``# asymmetric``, a roll of the wrong sign.
"""

from __future__ import annotations

import math
import re
import warnings
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path

import numpy as np
from scipy.interpolate import PchipInterpolator

from railsim.contact.conicity import CONICITY_AMPLITUDES, conicity_by_amplitude
from railsim.contact.defaults import HALF_GAUGE, NOMINAL_RADIUS, NORMAL_LOAD, POISSON, YOUNG_MODULUS
from railsim.contact.hertz import hertz_semi_axes_array
from railsim.contact.kalker import kalker_coefficients
from railsim.contact.names import TABLE
from railsim.contact.pair import ContactNotice
from railsim.contact.tables import ContactTable
from railsim.errors import InputError
from railsim.text_files import read_text_lines

#: Largest table file [bytes] and most rows.
MAX_FILE_BYTES = 64 * 1024**2
MAX_ROWS = 100_001
#: Half range of lateral displacements a table must reach at least, and may reach at most [m].
MIN_HALF_RANGE = 2e-3
MAX_HALF_RANGE = 0.05
#: A two-wheel table is mirror-symmetric when left(y) and right(-y) agree this well (radius [m], angle [rad]).
SYMMETRY_RADIUS = 1e-6
SYMMETRY_ANGLE = 1e-4
#: A centred rolling radius this far from the model's r_0 [m] is worth a note (the radii are shifted to r_0).
RADIUS_NOTE = 0.5e-3
#: Physical ranges of the channels (SI): a value outside is a wrong unit or a wrong column.
RANGES = {
    "y": (-MAX_HALF_RANGE, MAX_HALF_RANGE),
    "r": (0.2, 0.7),
    "dr": (-0.1, 0.1),
    "delta": (-1.4, 1.4),
    "phi_w": (-0.05, 0.05),
    "z_w": (-0.02, 0.02),
    "a": (1e-5, 0.03),
    "b": (1e-5, 0.03),
    "A": (0.1, 1e4),
    "B": (0.1, 1e4),
    "N": (1.0, 1e6),
    "C": (1e-3, 100.0),
    "yc": (0.3, 1.2),
}

#: Units by dimension: factor to SI.
_UNITS = {
    "length": {"m": 1.0, "mm": 1e-3, "um": 1e-6, "µm": 1e-6},
    "angle": {"rad": 1.0, "mrad": 1e-3, "deg": math.pi / 180.0, "°": math.pi / 180.0},
    "curvature": {"1/m": 1.0, "m^-1": 1.0, "1/mm": 1e3, "mm^-1": 1e3},
    "force": {"n": 1.0, "kn": 1e3},
    "none": {"": 1.0, "-": 1.0, "1": 1.0},
}
#: Dimension of each quantity (the column name without its side).
_DIMENSIONS = {
    "y": "length",
    "r": "length",
    "dr": "length",
    "delta": "angle",
    "phi_w": "angle",
    "z_w": "length",
    "a": "length",
    "b": "length",
    "A": "curvature",
    "B": "curvature",
    "N": "force",
    "C11": "none",
    "C22": "none",
    "C23": "none",
    "C33": "none",
    "yc": "length",
}
_SIDED = ("r", "delta", "a", "b", "A", "B", "N", "C11", "C22", "C23", "C33", "yc")
_HEADER = re.compile(r"^\s*([A-Za-z][\w]*)\s*(?:[\[(]\s*([^\])]*?)\s*[\])])?\s*$")
_SPLIT = re.compile(r"[,;\t ]+")
_DYTSI_MARKERS = ("rh(", "normalforce", "tandja", "r0j")
#: Columns of the DYTSI/RSGEO layout (0-based), SI units.
_DYTSI_COLUMNS = {"y": 0, "N": 1, "delta": 2, "a": 3, "b": 4, "yc": 5, "r": 6, "C11": 7, "C22": 8, "C23": 9}


class ContactTableError(InputError):
    """A tabulated contact that cannot be used: one line naming the file and the column."""


class ContactTableNotice(ContactNotice):
    """Something about a tabulated contact that changed nothing wrong but should be known (the radius shift).

    The command line prints it as one ``note:`` line.
    """


@dataclass
class TabulatedContact:
    """Contact functions of both wheels on a uniform grid of lateral displacements (model conventions, SI).

    Attributes
    ----------
    y : numpy.ndarray
        Wheelset lateral displacements [m], uniform and increasing, + to the right.
    left, right : dict of str to numpy.ndarray
        Per wheel: ``r`` rolling radius [m], ``delta`` contact angle from the axle [rad],
        ``a``, ``b`` Hertz semi-axes at ``normal_load`` [m], ``C11``…``C33`` Kalker's
        coefficients [-], and ``yc`` the contact point's distance from the wheelset centre
        [m] when known.
    roll : numpy.ndarray
        Wheelset roll [rad], + when the right side goes down.
    height : numpy.ndarray
        Axle height [m], + down, 0 at y = 0.
    normal_load : float
        Reference normal load of the semi-axes [N].
    description : str
        ``table:<file name>`` (what the runtime table and the headlines show).
    source : str
        The file path.
    layout : str
        ``"csv"`` or ``"dytsi"``.
    symmetric : bool
        Whether the left wheel is the mirror image of the right one.
    derived : list of str
        What was computed rather than read (``roll and height``, ``semi-axes``, ``C33``…).
    radius_shift : float
        Constant added to both rolling radii so that the centred wheelset rolls on r_0 [m].
    notes : list of str
        What a reader should know (the radius shift), issued as :class:`ContactTableNotice` at every read.
    """

    y: np.ndarray
    left: dict[str, np.ndarray]
    right: dict[str, np.ndarray]
    roll: np.ndarray
    height: np.ndarray
    normal_load: float
    description: str
    source: str
    layout: str
    symmetric: bool
    derived: list[str] = field(default_factory=list)
    radius_shift: float = 0.0
    notes: list[str] = field(default_factory=list)
    nominal_radius: float = NOMINAL_RADIUS
    half_gauge: float = HALF_GAUGE

    def conicity(self, amplitudes=None) -> dict[float, float]:
        """Equivalent conicity (EN 15302, Klingel integration) by amplitude [m] -> [-].

        Amplitudes (default :data:`railsim.contact.conicity.CONICITY_AMPLITUDES`) whose orbit leaves the
        table are left out (:func:`~railsim.contact.conicity.conicity_by_amplitude`); the contact spacing
        is the file's, else the model's 2 a_0.
        """
        e = self.half_spacing or self.half_gauge
        return conicity_by_amplitude(self.y, self.delta_r, self.nominal_radius, e, amplitudes or CONICITY_AMPLITUDES)

    @property
    def delta_r(self) -> np.ndarray:
        """Rolling-radius difference r_R - r_L [m]."""
        return self.right["r"] - self.left["r"]

    @property
    def half_spacing(self) -> float | None:
        """Half the distance of the contact points of the centred wheelset [m], when the file gives them."""
        if "yc" not in self.right:
            return None
        k0 = int(np.argmin(np.abs(self.y)))
        return 0.5 * float(self.right["yc"][k0] + self.left["yc"][k0])

    def table(self) -> ContactTable:
        """The runtime contact table of the compiled vehicle."""
        ch = {
            "r_L": self.left["r"],
            "r_R": self.right["r"],
            "delta_L": self.left["delta"],
            "delta_R": self.right["delta"],
            "phi_w": self.roll,
            "z_w": self.height,
        }
        for side, data in (("L", self.left), ("R", self.right)):
            for key in ("a", "b", "C11", "C22", "C23", "C33"):
                ch[f"{key}_{side}"] = data[key]
        return ContactTable(self.y.copy(), ch, self.description, self.normal_load)


# ---------------------------------------------------------------------------
# the constraint of rigid contact: roll and height from the contact angles
# ---------------------------------------------------------------------------


def roll_and_height(
    y: np.ndarray,
    angle_left: np.ndarray,
    angle_right: np.ndarray,
    radius_left: np.ndarray,
    radius_right: np.ndarray,
    arm_left: np.ndarray,
    arm_right: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """Wheelset roll and axle height that keep both wheels on their rails, from the contact functions.

    Both contacts stay closed: at each the velocity of the wheel's material
    point along the common normal is zero.  With the roll theta positive when
    the right side rises, the contact angles in track axes
    theta_R = delta_R + theta and theta_L = delta_L - theta, the rolling radii r
    and the lateral arms l of the contact points from the wheelset centre,
    this gives (first order in the increments, exact in the configuration)

        d theta / dy = (tan theta_R + tan theta_L) / (l_R + l_L - r_R tan theta_R - r_L tan theta_L)
        d z / dy     = [tan theta_R (1 + r_R theta') - tan theta_L (1 + r_L theta') - (l_R - l_L) theta'] / 2

    (z up), integrated from y = 0, where both are zero, with the trapezoidal
    rule.  Conical wheels on knife-edge rails give theta' = lambda / (l - r_0 lambda).

    Parameters
    ----------
    y : numpy.ndarray
        Lateral displacements [m], increasing, containing 0 (to round-off).
    angle_left, angle_right : numpy.ndarray
        Contact angles measured from the axle [rad].
    radius_left, radius_right : numpy.ndarray
        Rolling radii [m].
    arm_left, arm_right : numpy.ndarray
        Lateral distances of the contact points from the wheelset centre [m], + outward.

    Returns
    -------
    (roll, height) : tuple of numpy.ndarray
        In the model's conventions: roll [rad] + when the right side goes down, height [m] + down.
    """
    k0 = int(np.argmin(np.abs(y)))
    theta = np.zeros_like(y)
    z = np.zeros_like(y)

    def rates(k: int, th: float) -> tuple[float, float]:
        tr = math.tan(angle_right[k] + th)
        tl = math.tan(angle_left[k] - th)
        rr, rl, lr, ll = radius_right[k], radius_left[k], arm_right[k], arm_left[k]
        dth = (tr + tl) / (lr + ll - rr * tr - rl * tl)
        dz = 0.5 * (tr * (1.0 + rr * dth) - tl * (1.0 + rl * dth) - (lr - ll) * dth)
        return dth, dz

    for step in (1, -1):  # outward from the centre, each step a predictor-corrector (Heun)
        k = k0
        while 0 <= k + step < y.size:
            h = y[k + step] - y[k]
            d1, z1 = rates(k, theta[k])
            d2, z2 = rates(k + step, theta[k] + h * d1)
            theta[k + step] = theta[k] + 0.5 * h * (d1 + d2)
            z[k + step] = z[k] + 0.5 * h * (z1 + z2)
            k += step
    return -theta, -z


# ---------------------------------------------------------------------------
# reading
# ---------------------------------------------------------------------------


def _read_lines(path: Path) -> list[str]:
    return read_text_lines(
        path,
        noun="contact table",
        max_bytes=MAX_FILE_BYTES,
        error=ContactTableError,
        regular_hint="give a contact-table text file",
        size_hint=" (a contact table has a few thousand rows): thin it out",
        empty_hint="a contact table has a header line of named columns and one row per lateral displacement",
        text_hint="a contact table is plain text",
    )


def _strip_comment(line: str) -> tuple[str, str]:
    """(data, comment) of one line: everything after ``#`` is a comment."""
    data, _, comment = line.partition("#")
    return data.strip(), comment.strip()


def _numbers(where: str, lineno: int, text: str, n: int) -> list[float]:
    tokens = [t for t in _SPLIT.split(text) if t]
    if len(tokens) != n:
        raise ContactTableError(f"{where}: line {lineno}: expected {n} numbers (one per column), got {len(tokens)}")
    try:
        values = [float(t) for t in tokens]
    except ValueError:
        bad = next(t for t in tokens if not _is_number(t))
        raise ContactTableError(f"{where}: line {lineno}: {bad[:30]!r} is not a number") from None
    if not all(math.isfinite(v) for v in values):
        raise ContactTableError(f"{where}: line {lineno}: values must be finite")
    return values


def _is_number(token: str) -> bool:
    try:
        float(token)
    except ValueError:
        return False
    return True


#: Column names that are case-sensitive: the semi-axes a, b and the Hertz curvature sums A, B.
_CASED = ("a", "b", "A", "B")
#: What a column may be called, for the messages.
_KNOWN = "y, r_L, r_R (or dr), delta_L, delta_R, phi_w, z_w, a_L, b_L, a_R, b_R (or A_*, B_*), N_*, C11_*…C33_*, yc_*"


def _canonical(where: str, name: str) -> tuple[str, str]:
    """(quantity, side) of a column name: ``r_L`` → (``r``, ``L``), ``delta`` → (``delta``, ``""``).

    Names are case-insensitive but for :data:`_CASED`; a side ``_L``/``_R`` only on :data:`_SIDED` quantities.
    """
    base, side = name, ""
    if name[-2:].lower() in ("_l", "_r"):
        base, side = name[:-2], name[-1].upper()
    if base in _CASED:
        quantity = base
    else:
        quantity = next((q for q in _DIMENSIONS if q not in _CASED and q.lower() == base.lower()), None)
    if quantity is None or (side and quantity not in _SIDED):
        raise ContactTableError(f"{where}: column {name!r} is not a contact function: expected {_KNOWN}")
    return quantity, side


def _unit_factor(where: str, column: str, quantity: str, unit: str | None) -> float:
    dimension = _DIMENSIONS[quantity]
    units = _UNITS[dimension]
    if unit is None:
        if dimension == "none":
            return 1.0
        raise ContactTableError(
            f"{where}: column {column!r} has no unit: write it in brackets, e.g. '{column} [{next(iter(units))}]'"
            f" (one of {', '.join(u for u in units if u)})"
        )
    key = unit.strip().lower() if dimension == "force" else unit.strip()
    if key not in units:
        raise ContactTableError(
            f"{where}: column {column!r}: unit {unit!r} is not a {dimension} unit (one of "
            f"{', '.join(u for u in units if u) or 'none'})"
        )
    return units[key]


def _csv_columns(where: str, lines: list[str]) -> tuple[dict[tuple[str, str], np.ndarray], dict[str, str]]:
    """The columns of a named-column table by (quantity, side) and the directives of its comments."""
    directives: dict[str, str] = {}
    header: list[str] | None = None
    header_line = 0
    rows: list[list[float]] = []
    for lineno, raw in enumerate(lines, start=1):
        data, comment = _strip_comment(raw)
        if comment:
            key, sep, value = comment.partition("=")
            if not sep:
                key, sep, value = comment.partition(":")
            directives[key.strip().lower()] = value.strip() if sep else ""
        if not data:
            continue
        if header is None:
            header, header_line = [t for t in re.split(r"[,;\t]+|\s{2,}", data) if t.strip()], lineno
            if len(header) == 1 and " " in data.strip():
                header = [t for t in _SPLIT.split(data) if t]
            continue
        rows.append(_numbers(where, lineno, data, len(header)))
        if len(rows) > MAX_ROWS:
            raise ContactTableError(f"{where}: more than {MAX_ROWS} rows: thin the table out")
    if header is None or not rows:
        raise ContactTableError(f"{where}: expected a header line of named columns and rows of numbers below it")
    values = np.array(rows)
    columns: dict[tuple[str, str], np.ndarray] = {}
    for j, text in enumerate(header):
        m = _HEADER.match(text.strip().strip('"'))
        if not m:
            raise ContactTableError(
                f"{where}: line {header_line}: column header {text.strip()[:40]!r} is not 'name [unit]'"
            )
        name, unit = m.group(1), m.group(2)
        quantity, side = _canonical(where, name)
        if (quantity, side) in columns:
            raise ContactTableError(f"{where}: column {name!r} is given twice")
        with np.errstate(over="ignore"):
            scaled = values[:, j] * _unit_factor(where, name, quantity, unit)
        if not np.all(np.isfinite(scaled)):
            k = int(np.argmax(~np.isfinite(scaled)))
            raise ContactTableError(f"{where}: column {name!r}, row {k + 1}: {values[k, j]:g} {unit} is out of range")
        columns[(quantity, side)] = scaled
    return columns, directives


def _dytsi_columns(where: str, lines: list[str]) -> tuple[dict[tuple[str, str], np.ndarray], dict[str, str]]:
    rows = []
    n = None
    for lineno, raw in enumerate(lines, start=1):
        text = raw.strip()
        if not text or text.startswith("#") or text.startswith('"'):
            continue
        count = len(text.split())
        n = count if n is None else n
        if n < 10:
            raise ContactTableError(f"{where}: line {lineno}: the DYTSI/RSGEO layout has at least 10 columns, got {n}")
        rows.append(_numbers(where, lineno, text, n))
        if len(rows) > MAX_ROWS:
            raise ContactTableError(f"{where}: more than {MAX_ROWS} rows: thin the table out")
    if not rows:
        raise ContactTableError(f"{where}: no rows of numbers below the DYTSI/RSGEO header")
    values = np.array(rows)
    return {(q, ""): values[:, j].copy() for q, j in _DYTSI_COLUMNS.items()}, {}


def is_dytsi(lines: list[str]) -> bool:
    """Whether a table's header is the DYTSI/RSGEO layout's quoted column names."""
    for raw in lines[:10]:
        low = raw.lower()
        if '"' in low and any(m in low for m in _DYTSI_MARKERS):
            return True
    return False


# ---------------------------------------------------------------------------
# checks and the uniform grid
# ---------------------------------------------------------------------------


def _check_range(where: str, column: str, quantity: str, values: np.ndarray, y: np.ndarray) -> None:
    key = "C" if quantity.startswith("C") else quantity
    lo, hi = RANGES[key]
    bad = np.flatnonzero((values < lo) | (values > hi))
    if bad.size:
        k = int(bad[0])
        dim = _DIMENSIONS[quantity]
        unit = {"length": "m", "angle": "rad", "curvature": "1/m", "force": "N", "none": ""}[dim]
        raise ContactTableError(
            f"{where}: column {column!r} at y = {1e3 * y[k]:.3f} mm: {values[k]:.6g} {unit} is outside the physical"
            f" range [{lo:g}, {hi:g}] {unit}: check the column's unit"
        )


def _uniform_grid(where: str, y: np.ndarray, mirrored: bool) -> tuple[np.ndarray, bool]:
    """The uniform grid of the runtime table and whether it is the file's own grid (no resampling)."""
    lo, hi = float(y[0]), float(y[-1])
    if mirrored:
        lo, hi = max(lo, -hi), min(hi, -lo)
    if not (lo <= 0.0 <= hi) or min(-lo, hi) < MIN_HALF_RANGE:
        raise ContactTableError(
            f"{where}: column 'y' spans {1e3 * y[0]:.3g} to {1e3 * y[-1]:.3g} mm"
            + (" (the mirrored range of a one-wheel table is symmetric)" if mirrored else "")
            + f": it must reach at least {1e3 * MIN_HALF_RANGE:g} mm on either side of the centred position y = 0"
        )
    dy = np.diff(y)
    step = float(np.min(dy))
    own = y[(y >= lo - 1e-12) & (y <= hi + 1e-12)]
    uniform = np.allclose(np.diff(own), step, rtol=1e-6, atol=0.0)
    symmetric = not mirrored or np.allclose(own, -own[::-1], rtol=0.0, atol=1e-3 * step)
    if uniform and symmetric and np.min(np.abs(own)) < 1e-3 * step:
        return own, True
    n = min(int(math.ceil((hi - lo) / step)) + 1, MAX_ROWS)
    if mirrored:
        n += (n + 1) % 2  # an odd count puts a point on y = 0
    grid = np.linspace(lo, hi, n)
    return grid, False


def _on_grid(y: np.ndarray, values: np.ndarray, grid: np.ndarray, own: bool, mirror: bool) -> np.ndarray:
    """``values`` (given on ``y``) on ``grid``, at -grid for ``mirror``."""
    at = -grid if mirror else grid
    if own:
        idx = np.searchsorted(y, grid - 1e-12 * max(1.0, float(np.max(np.abs(y)))))
        idx = np.clip(idx, 0, y.size - 1)
        out = values[idx]
        return out[::-1].copy() if mirror else out.copy()
    return PchipInterpolator(y, values)(at)


def _contact(
    where: str,
    columns: dict[tuple[str, str], np.ndarray],
    directives: dict[str, str],
    *,
    layout: str,
    nominal_radius: float,
    half_gauge: float,
    normal_load: float,
    young_modulus: float,
    poisson: float,
) -> TabulatedContact:
    if ("y", "") not in columns:
        raise ContactTableError(f"{where}: no column 'y' (the wheelset's lateral displacement, e.g. 'y [mm]')")
    y = columns.pop(("y", ""))
    d = np.diff(y)
    if np.any(d <= 0):
        k = int(np.argmax(d <= 0))
        raise ContactTableError(
            f"{where}: column 'y' must increase from row to row: {1e3 * y[k + 1]:.6g} mm follows {1e3 * y[k]:.6g} mm"
        )
    _check_range(where, "y", "y", y, y)
    sides = {s for _, s in columns}
    one_wheel = "" in {s for q, s in columns if q in _SIDED}
    if one_wheel and (sides & {"L", "R"}):
        raise ContactTableError(
            f"{where}: mixes one-wheel columns (r, delta, ...) with per-wheel ones (r_L, r_R, ...): use one kind"
        )
    for (q, s), values in columns.items():
        name = q + (f"_{s}" if s else "")
        _check_range(where, name, q, values, y)

    def get(q: str, s: str) -> np.ndarray | None:
        return columns.get((q, "" if one_wheel else s))

    derived: list[str] = []
    if not one_wheel:
        for s in "LR":
            if get("delta", s) is None:
                raise ContactTableError(f"{where}: no column 'delta_{s}' (contact angle of the {s} wheel)")
    elif get("delta", "R") is None:
        raise ContactTableError(f"{where}: no column 'delta' (the contact angle) or 'delta_L' and 'delta_R'")
    radius_given = get("r", "R") is not None
    if not radius_given and ("dr", "") not in columns:
        raise ContactTableError(f"{where}: no rolling radii: give 'r_L' and 'r_R' (or 'r'), or 'dr'")
    if not one_wheel and radius_given and (get("r", "L") is None or get("r", "R") is None):
        raise ContactTableError(f"{where}: give both 'r_L' and 'r_R', or 'dr'")

    grid, own = _uniform_grid(where, y, mirrored=one_wheel)
    left: dict[str, np.ndarray] = {}
    right: dict[str, np.ndarray] = {}
    for q in _SIDED:
        for s, out in (("L", left), ("R", right)):
            col = get(q, s)
            if col is not None:
                out[q] = _on_grid(y, col, grid, own, mirror=one_wheel and s == "L")
    if not radius_given:
        dr = _on_grid(y, columns[("dr", "")], grid, own, mirror=False)
        right["r"], left["r"] = nominal_radius + 0.5 * dr, nominal_radius - 0.5 * dr
        derived.append("radii from dr")
    k0 = int(np.argmin(np.abs(grid)))
    centre = 0.5 * float(left["r"][k0] + right["r"][k0])
    shift = nominal_radius - centre
    left["r"], right["r"] = left["r"] + shift, right["r"] + shift

    rising = right["r"][-1] - right["r"][0]
    if rising < 0:
        raise ContactTableError(
            f"{where}: the right wheel's rolling radius falls as the wheelset moves right (y > 0): the table is"
            " the left wheel's, or its y points to the left: negate the y column"
        )
    symmetric = one_wheel
    if not one_wheel:
        mirror_grid = np.allclose(grid, -grid[::-1], atol=1e-12)
        symmetric = mirror_grid and bool(
            np.max(np.abs(left["r"] - right["r"][::-1])) < SYMMETRY_RADIUS
            and np.max(np.abs(left["delta"] - right["delta"][::-1])) < SYMMETRY_ANGLE
        )
        if not symmetric and "asymmetric" not in directives:
            if mirror_grid:
                k = int(np.argmax(np.abs(left["r"] - right["r"][::-1])))
                gap = 1e3 * (left["r"][k] - right["r"][::-1][k])
                what = f"r_L({1e3 * grid[k]:.3f} mm) - r_R({-1e3 * grid[k]:.3f} mm) = {gap:.4f} mm"
            else:
                what = "its y range is not symmetric about 0"
            raise ContactTableError(
                f"{where}: the two wheels are not mirror images ({what}): if the pair is asymmetric (measured wheels),"
                " declare it with a comment line '# asymmetric'"
            )

    # semi-axes: given, or from the curvature sums; then at the reference load
    file_load = _declared_load(where, directives)
    for s, out in (("L", left), ("R", right)):
        side = "" if one_wheel else f"_{s}"
        if "a" in out and "b" in out:  # given at the file's load (per row, or declared): scaled to N_0 as N^(1/3)
            load = out.get("N", None if file_load is None else np.full_like(grid, file_load))
            if load is not None:
                scale = np.cbrt(normal_load / load)
                out["a"], out["b"] = out["a"] * scale, out["b"] * scale
        elif "A" in out and "B" in out:  # Hertz at N_0 directly (its semi-axes grow as N^(1/3) at fixed A, B)
            try:
                out["a"], out["b"] = hertz_semi_axes_array(normal_load, out["A"], out["B"], young_modulus, poisson)
            except ValueError as exc:
                raise ContactTableError(f"{where}: columns 'A{side}', 'B{side}': no Hertz ellipse ({exc})") from None
            if "semi-axes from A, B (Hertz)" not in derived:
                derived.append("semi-axes from A, B (Hertz)")
        else:
            raise ContactTableError(
                f"{where}: no contact ellipse: give the semi-axes 'a{side}' and 'b{side}', or the Hertz curvature"
                f" sums 'A{side}' and 'B{side}'"
            )
        try:
            computed = kalker_coefficients(out["a"] / out["b"], poisson)
        except ValueError as exc:
            raise ContactTableError(f"{where}: columns 'a{side}', 'b{side}': no Kalker coefficients ({exc})") from None
        missing = [c for c in ("C11", "C22", "C23", "C33") if c not in out]
        for c, v in zip(("C11", "C22", "C23", "C33"), computed, strict=True):
            out.setdefault(c, np.asarray(v, dtype=float))
        if missing and f"{', '.join(missing)} (Kalker)" not in derived:
            derived.append(f"{', '.join(missing)} (Kalker)")

    roll, height = (columns.get((q, "")) for q in ("phi_w", "z_w"))
    if height is not None:
        height = _on_grid(y, height, grid, own, mirror=False)
    if roll is not None:
        roll = _on_grid(y, roll, grid, own, mirror=False)
        roll = roll - roll[k0] if symmetric else roll
        slope = np.polyfit(grid[np.abs(grid) < 2e-3], roll[np.abs(grid) < 2e-3], 1)[0]
        dr_slope = np.polyfit(grid[np.abs(grid) < 2e-3], (right["r"] - left["r"])[np.abs(grid) < 2e-3], 1)[0]
        if slope * dr_slope > 0:
            raise ContactTableError(
                f"{where}: column 'phi_w' has the sign of the rolling-radius difference near y = 0: the roll is + when"
                " the right side goes DOWN, and the climbing right wheel lifts it: negate the column"
            )
    if roll is None or height is None:
        if not symmetric and roll is None:
            raise ContactTableError(
                f"{where}: an asymmetric table must give the wheelset roll 'phi_w' (it is not zero at y = 0)"
            )
        arm_r = right.get("yc", np.full_like(grid, half_gauge))
        arm_l = left.get("yc", np.full_like(grid, half_gauge))
        roll_d, height_d = roll_and_height(grid, left["delta"], right["delta"], left["r"], right["r"], arm_l, arm_r)
        missing = [what for what, given in (("roll", roll), ("height", height)) if given is None]
        derived.append(f"{' and '.join(missing)} (rigid contact)")
        roll = roll_d if roll is None else roll
        height = height_d if height is None else height
    height = height - height[k0]
    name = Path(where).name
    contact = TabulatedContact(
        y=grid,
        left=left,
        right=right,
        roll=roll,
        height=height,
        normal_load=normal_load,
        description=f"{TABLE}{name}",
        source=where,
        layout=layout,
        symmetric=symmetric,
        derived=derived,
        radius_shift=shift,
        nominal_radius=nominal_radius,
        half_gauge=half_gauge,
    )
    if abs(shift) > RADIUS_NOTE:
        contact.notes.append(
            f"{where}: the centred rolling radius {1e3 * centre:.2f} mm is not r_0 = {1e3 * nominal_radius:.2f} mm:"
            f" both radii shifted by {1e3 * shift:+.2f} mm (give --param r_0={centre:.4g} to keep the table's)"
        )
    return contact


def _declared_load(where: str, directives: dict[str, str]) -> float | None:
    text = directives.get("normal_load")
    if text is None:
        return None
    m = re.fullmatch(r"([-+0-9.eE]+)\s*(N|kN)?", text.strip())
    if not m or not _is_number(m.group(1)) or float(m.group(1)) <= 0:
        raise ContactTableError(f"{where}: '# normal_load = {text}': expected a positive load such as 66.15 kN")
    return float(m.group(1)) * (1e3 if (m.group(2) or "N") == "kN" else 1.0)


def read_contact_table(
    path: str | Path,
    *,
    nominal_radius: float = NOMINAL_RADIUS,
    half_gauge: float = HALF_GAUGE,
    normal_load: float = NORMAL_LOAD,
    young_modulus: float = YOUNG_MODULUS,
    poisson: float = POISSON,
) -> TabulatedContact:
    """Read a tabulated contact (see the module docstring for the layouts).

    Parameters
    ----------
    path : str or Path
        The table file.
    nominal_radius : float
        The model's r_0 [m]: the centred wheelset's rolling radius after the shift.
    half_gauge : float
        The model's a_0 [m]: the contact points' arm when the file does not give their positions.
    normal_load : float
        The model's N_0 [N], the reference load of the runtime semi-axes.
    young_modulus, poisson : float
        Elastic constants [Pa], [-] (semi-axes from curvature sums, Kalker's coefficients).

    Returns
    -------
    TabulatedContact

    Raises
    ------
    ContactTableError
        One line naming the file and the column (module docstring).
    """
    p = Path(path).expanduser()
    where = str(p)
    try:
        stat = p.stat()
        key = (str(p.resolve()), stat.st_mtime_ns, stat.st_size)
    except OSError:
        key = (where, 0, 0)
    contact = _read_cached(key, where, nominal_radius, half_gauge, normal_load, young_modulus, poisson)
    for note in contact.notes:  # at every read, not only the first (the file is read once per process)
        warnings.warn(ContactTableNotice(note), stacklevel=2)
    return contact


@lru_cache(maxsize=16)
def _read_cached(key, where, nominal_radius, half_gauge, normal_load, young_modulus, poisson) -> TabulatedContact:
    lines = _read_lines(Path(where))
    if is_dytsi(lines):
        columns, directives = _dytsi_columns(where, lines)
        layout = "dytsi"
    else:
        columns, directives = _csv_columns(where, lines)
        layout = "csv"
    return _contact(
        where,
        columns,
        directives,
        layout=layout,
        nominal_radius=nominal_radius,
        half_gauge=half_gauge,
        normal_load=normal_load,
        young_modulus=young_modulus,
        poisson=poisson,
    )
