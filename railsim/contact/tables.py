"""Contact tables: wheel–rail geometry versus wheelset lateral displacement.

A :class:`ContactTable` holds, on a uniform grid of the wheelset lateral
displacement y [m], the channels the compiled model reads at run time
(:data:`modelgen.contact.CONTACT_CHANNELS`): rolling radii, contact angles
(from the axle), wheelset roll and height, Hertz semi-axes at the reference
load ``N_0`` and Kalker's coefficients.  :meth:`ContactTable.cubic_coefficients`
turns them into the per-interval cubics of the C runtime: a shape-preserving
(PCHIP) cubic per channel, continuously differentiable and free of overshoot
at the jumps of flange contact, whose exact derivatives the generated
Jacobian uses.

:func:`conical_table` is the analytic case of conical wheels (constant
conicity) on rails with a circular crown, used as the default until
profiles are given.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.interpolate import PchipInterpolator

from modelgen.channels import CONTACT_CHANNELS, PRIMARY_CHANNELS
from railsim.contact.defaults import NOMINAL_RADIUS, NORMAL_LOAD, POISSON, YOUNG_MODULUS
from railsim.contact.hertz import hertz_semi_axes
from railsim.contact.kalker import kalker_coefficients
from railsim.errors import InputError

#: Documented default conicity of the conical case [-].
DEFAULT_CONICITY = 0.05
#: Rail crown radius of the conical case [m] (60E1 head, R300).
DEFAULT_RAIL_CROWN_RADIUS = 0.3


@dataclass
class ContactTable:
    """Contact geometry on a uniform grid.

    Attributes
    ----------
    y : numpy.ndarray
        Wheelset lateral displacements [m], uniform and increasing.
    channels : dict of str to numpy.ndarray
        One array per entry of ``CONTACT_CHANNELS`` (SI units: m, rad, 1).
    description : str
        What the table was made from (e.g. ``conical:0.05``).
    normal_load : float
        Reference normal load N_0 of the semi-axes [N].
    """

    y: np.ndarray
    channels: dict[str, np.ndarray]
    description: str
    normal_load: float
    _coefficients: np.ndarray | None = field(default=None, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        self.y = np.asarray(self.y, dtype=float)
        if self.y.ndim != 1 or self.y.size < 2:
            raise InputError("contact table: y must be a 1-D grid with at least two points")
        dy = np.diff(self.y)
        if not np.all(dy > 0) or not np.allclose(dy, dy[0], rtol=1e-9, atol=0):
            raise InputError("contact table: y must be uniform and increasing")
        missing = [c for c in PRIMARY_CHANNELS if c not in self.channels]
        if missing:
            raise InputError(f"contact table: missing channels {', '.join(missing)}")
        for c in PRIMARY_CHANNELS:
            arr = np.asarray(self.channels[c], dtype=float)
            if arr.shape != self.y.shape or not np.all(np.isfinite(arr)):
                raise InputError(f"contact table: channel {c!r} must be finite with the shape of y")
            self.channels[c] = arr

    def runtime_channels(self) -> dict[str, np.ndarray]:
        """All runtime channels: the primary ones, the sin/cos of the contact angles in track axes and the
        creep-coefficient products a b C11, a b C22, (a b)^1.5 C23, (a b)^2 C33 at the reference load."""
        ch = dict(self.channels)
        theta_l = ch["delta_L"] + ch["phi_w"]
        theta_r = ch["delta_R"] - ch["phi_w"]
        ch.update(
            sin_theta_L=np.sin(theta_l),
            cos_theta_L=np.cos(theta_l),
            sin_theta_R=np.sin(theta_r),
            cos_theta_R=np.cos(theta_r),
        )
        for side in ("L", "R"):
            ab = ch[f"a_{side}"] * ch[f"b_{side}"]
            ch[f"abC11_{side}"] = ab * ch[f"C11_{side}"]
            ch[f"abC22_{side}"] = ab * ch[f"C22_{side}"]
            ch[f"ab15C23_{side}"] = ab**1.5 * ch[f"C23_{side}"]
            ch[f"ab2C33_{side}"] = ab**2 * ch[f"C33_{side}"]
        return ch

    @property
    def dy(self) -> float:
        """Grid spacing [m]."""
        return float(self.y[1] - self.y[0])

    def cubic_coefficients(self) -> np.ndarray:
        """Per-interval cubic coefficients, shape (n - 1, n_channels, 4).

        In interval k with s = (y - y_k)/dy the value is
        c0 + s c1 + s^2 c2 + s^3 c3 (see ``modelgen/runtime/rt.h``).  Computed on the first call and
        kept (read-only): a table's channels are not changed after it is made.
        """
        if self._coefficients is None:  # once per table: every vehicle value made with it installs it again
            channels = self.runtime_channels()
            coefficients = local_cubic_coefficients(self.y, [channels[c] for c in CONTACT_CHANNELS])
            coefficients.setflags(write=False)
            self._coefficients = coefficients
        return self._coefficients


def local_cubic_coefficients(x: np.ndarray, channels: list[np.ndarray], h: float | None = None) -> np.ndarray:
    """PCHIP coefficients of ``channels`` over the uniform grid ``x`` in the runtime's local form.

    Shape (n - 1, n_channels, 4): in interval k with s = (x - x_k)/dx the value is
    c0 + s c1 + s^2 c2 + s^3 c3 (``modelgen/runtime/rt_model.h``); ``h`` is the grid spacing
    (default x[1] - x[0]).
    """
    h = float(x[1] - x[0]) if h is None else h
    out = np.empty((x.size - 1, len(channels), 4))
    for j, values in enumerate(channels):
        coef = PchipInterpolator(x, values).c  # scipy: value = sum_m c[m] (x - x_k)^(3-m)
        out[:, j, 0] = coef[3]
        out[:, j, 1] = coef[2] * h
        out[:, j, 2] = coef[1] * h**2
        out[:, j, 3] = coef[0] * h**3
    return out


def conical_table(
    conicity: float = DEFAULT_CONICITY,
    *,
    r0: float = NOMINAL_RADIUS,
    a0: float = 0.7465,
    rail_crown_radius: float = DEFAULT_RAIL_CROWN_RADIUS,
    normal_load: float = NORMAL_LOAD,
    young_modulus: float = YOUNG_MODULUS,
    poisson: float = POISSON,
    y_max: float = 0.02,
    n: int = 401,
) -> ContactTable:
    """Contact table of conical wheels on rails with a circular crown.

    Parameters
    ----------
    conicity : float
        Tread conicity lambda = tan(gamma) [-]; must be positive.
    r0 : float
        Nominal rolling radius [m].
    a0 : float
        Half the lateral distance of the contact points [m].
    rail_crown_radius : float
        Transverse radius of the rail head [m].
    normal_load : float
        Reference normal load N_0 of the semi-axes [N].
    young_modulus, poisson : float
        Elastic constants of wheel and rail [Pa], [-].
    y_max : float
        Half range of the table [m].
    n : int
        Number of grid points.

    Returns
    -------
    ContactTable
        r_L = r0 - lambda y, r_R = r0 + lambda y (exactly), contact angles
        atan(lambda) on both wheels, roll phi_w = -lambda y/a0 (the right wheel
        climbs when y > 0, lifting the right side, z downward), height 0, and
        the Hertz ellipse of a flat-transverse wheel of radius r0 on the rail
        crown, with Kalker's coefficients at its axis ratio.
    """
    if not conicity > 0:
        raise InputError(f"conical profile: conicity must be positive, got {conicity!r}")
    y = np.linspace(-y_max, y_max, n)
    gamma = np.arctan(conicity)
    a, b = hertz_semi_axes(normal_load, 0.5 / r0, 0.5 / rail_crown_radius, young_modulus, poisson)
    c11, c22, c23, c33 = kalker_coefficients(a / b, poisson)
    ones = np.ones_like(y)
    ch = {
        "r_L": r0 - conicity * y,
        "r_R": r0 + conicity * y,
        "delta_L": gamma * ones,
        "delta_R": gamma * ones,
        "phi_w": -conicity * y / a0,
        "z_w": 0.0 * y,
    }
    for side in ("L", "R"):
        ch[f"a_{side}"] = a * ones
        ch[f"b_{side}"] = b * ones
        ch[f"C11_{side}"] = c11 * ones
        ch[f"C22_{side}"] = c22 * ones
        ch[f"C23_{side}"] = c23 * ones
        ch[f"C33_{side}"] = c33 * ones
    return ContactTable(y, ch, f"conical:{conicity:g}", normal_load)
