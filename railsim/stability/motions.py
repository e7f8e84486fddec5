"""The vehicle's motions by name: how hunting is started, where the flange is, what a cycle is called.

In: a model with declared wheelsets and bogies (:mod:`railsim.model.state_roles`) and its contact table.
Out: :func:`bogie_disturbance` (a bogie displaced and yawed together, the start of the large bogie
hunting), :func:`flange_clearance` (where the contact reaches the flange) and :func:`branch_name` (a
cycle's name from its frequency and the wheelsets that take part).  Used by the hunting ensemble, the
critical speed and the bifurcation diagram alike.
"""

from __future__ import annotations

import numpy as np

from railsim.errors import InputError
from railsim.model.state_roles import bogie_dofs, wheelset_lateral
from railsim.stability.attractors import Attractor
from railsim.units import kmh


def bogie_disturbance(model, x_eq, *, lateral: float = 7e-3, yaw: float = 3e-3, bogies=(1,)) -> np.ndarray:
    """The equilibrium with the wheelsets and frame of each given bogie displaced by ``lateral`` [m] and yawed
    by ``yaw`` [rad] together (the large 2 Hz bogie hunting is reached this way, not from one wheelset).

    Bogies are numbered from 1 in state order of their frames, their DOFs from the model's state roles
    (:func:`railsim.model.state_roles.bogie_dofs`)."""
    x = np.array(x_eq, dtype=float)
    dofs = bogie_dofs(model)
    for b in bogies:
        if b not in dofs:
            raise InputError(f"no bogie {b}: the model has {len(dofs)}")
        ys, psis = dofs[b]
        for name in ys:
            x[model.state_index(name)] += lateral
        for name in psis:
            x[model.state_index(name)] += yaw
    return x


def flange_clearance(model) -> float | None:
    """Lateral displacement [m] at which the wheelsets reach flange contact on the model's contact table.

    The smallest |y| at which a contact angle exceeds 0.5 rad (29°, far
    above any tread's slope: the flange root); None for a table without one.
    """
    table = getattr(model, "contact_table", None)
    if table is None:
        return None
    y = np.asarray(table.y)
    steep = np.zeros(y.shape, dtype=bool)
    for c in ("delta_L", "delta_R"):
        if c in table.channels:
            steep |= np.abs(np.asarray(table.channels[c])) > 0.5
    return float(np.min(np.abs(y[steep]))) if np.any(steep) else None


def branch_name(model, a: Attractor, speed: float) -> str:
    """E.g. ``wheelset cycle of the front bogie, 20.77 Hz, 1.36 mm at 600 km/h``: the kind by frequency (bogie
    hunting below 8 Hz) and what takes part (the wheelsets that move by 30 % of the size or more: a bogie's,
    both bogies', or the wheelsets by number)."""
    kind = "bogie hunting" if a.frequency < 8.0 else "wheelset cycle"
    wheelsets = wheelset_lateral(model)
    moving = {n for n in wheelsets if a.amplitudes.get(n, 0.0) >= 0.3 * a.size}
    bogies = bogie_dofs(model)
    whole = [b for b, (ys, _) in sorted(bogies.items()) if moving == {n for n in ys if n in wheelsets}]
    if len(bogies) >= 2 and whole:
        kind += f" of the {dict(zip(sorted(bogies), ('front', 'rear'))).get(whole[0], f'{whole[0]}.')} bogie"
    elif len(bogies) >= 2 and moving == set(wheelsets):
        kind += " of both bogies" if len(bogies) == 2 else " of every bogie"
    elif len(wheelsets) > 1 and moving:
        numbers = [str(k + 1) for k, n in enumerate(wheelsets) if n in moving]
        kind += f" of wheelset{'s' if len(numbers) > 1 else ''} {', '.join(numbers)}"
    freq = f"{a.frequency:.2f} Hz" if np.isfinite(a.frequency) else "no frequency"
    return f"{kind}, {freq}, {1e3 * a.size:.2f} mm at {kmh(speed):.0f} km/h"
