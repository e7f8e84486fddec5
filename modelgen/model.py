"""The Python face of a compiled model: names, parameters, RHS, Jacobian.

In: a loaded extension module produced by :mod:`modelgen.build`.
Out: :class:`CompiledODE` with ``state_names``, ``param_names``, ``params``
(a mutable mapping whose assignments write straight into the runtime
parameter vector, no rebuild), ``rhs(t, x)`` and ``jacobian(t, x)``.
"""

from __future__ import annotations

import json
from collections.abc import Iterator, Mapping, MutableMapping
from types import ModuleType

import numpy as np


class ParameterMap(MutableMapping[str, float]):
    """Named view of a model's runtime parameter vector.

    Assigning ``params["V"] = 150.0`` updates the vector used by the compiled
    code at once.  Keys are fixed by the model: unknown names raise
    ``KeyError`` naming the parameter, and parameters cannot be deleted.
    """

    def __init__(self, vector: np.ndarray, names: list[str], owner: str) -> None:
        self._vector = vector
        self._index = {n: i for i, n in enumerate(names)}
        self._owner = owner

    def _position(self, key: str) -> int:
        try:
            return self._index[key]
        except KeyError:
            raise KeyError(f"model {self._owner!r} has no parameter {key!r}") from None

    def __getitem__(self, key: str) -> float:
        return float(self._vector[self._position(key)])

    def __setitem__(self, key: str, value: float) -> None:
        v = float(value)
        if not np.isfinite(v):
            raise ValueError(f"parameter {key!r} of model {self._owner!r} must be finite, got {value!r}")
        self._vector[self._position(key)] = v

    def __delitem__(self, key: str) -> None:
        raise TypeError("parameters of a compiled model cannot be deleted")

    def __iter__(self) -> Iterator[str]:
        return iter(self._index)

    def __len__(self) -> int:
        return len(self._index)

    def __repr__(self) -> str:
        inner = ", ".join(f"{k}={self[k]:.6g}" for k in self._index)
        return f"ParameterMap({inner})"

    def vector(self) -> np.ndarray:
        """A copy of the parameter vector in model order."""
        return np.array(self._vector, dtype=float)


class CompiledODE:
    """A compiled explicit ODE system ``dx/dt = f(t, x; p)``.

    Parameters
    ----------
    extension : module
        The loaded extension (from :func:`modelgen.build.cached_build`).
    defaults : mapping of str to float, optional
        Initial parameter values (others start at 0).
    """

    def __init__(self, extension: ModuleType, defaults: Mapping[str, float] | None = None) -> None:
        self._ext = extension
        self.core = extension.CompiledModel()
        self.name: str = extension.NAME
        self.fingerprint: str = extension.FINGERPRINT
        self.state_names: list[str] = list(extension.STATE_NAMES)
        self.param_names: list[str] = list(extension.PARAM_NAMES)
        self.params = ParameterMap(self.core.p, self.param_names, self.name)
        for k, v in (defaults or {}).items():
            self.params[k] = v
        self._state_index = {n: i for i, n in enumerate(self.state_names)}
        #: Role of every state (name, kind, body, dof, unit, spin) from the derivation (see
        #: :func:`modelgen.generated.state_info`); a model without it (``build_ode``) has kind ``state``.
        meta = json.loads(getattr(extension, "METADATA_JSON", "") or "{}")
        self.state_info: list[dict] = meta.get("state_info") or [
            {"name": n, "kind": "state", "body": "", "dof": "", "unit": "", "spin": False} for n in self.state_names
        ]
        #: Output channels of the generated ``outputs`` function (names, SI units, descriptions).
        self.output_names: list[str] = list(getattr(extension, "OUTPUT_NAMES", ()))
        self.output_units: list[str] = list(getattr(extension, "OUTPUT_UNITS", ()))
        self.output_descriptions: list[str] = list(getattr(extension, "OUTPUT_DESCRIPTIONS", ()))
        #: Per output channel: name, unit, description, quantity, body, side and element (see
        #: :class:`modelgen.system.OutputChannel`); quantity "" where the module does not say.
        self.output_info: list[dict] = meta.get("outputs") or []
        if [o.get("name") for o in self.output_info] != self.output_names:
            self.output_info = [
                {"name": n, "unit": u, "description": d, "quantity": "", "body": "", "side": "", "element": ""}
                for n, u, d in zip(self.output_names, self.output_units, self.output_descriptions)
            ]

    @property
    def n_states(self) -> int:
        """Number of states."""
        return len(self.state_names)

    def state_index(self, name: str) -> int:
        """Position of state ``name`` in the state vector."""
        try:
            return self._state_index[name]
        except KeyError:
            raise KeyError(f"model {self.name!r} has no state {name!r}") from None

    def rhs(self, t: float, x: np.ndarray) -> np.ndarray:
        """Right-hand side dx/dt at time ``t`` [s] and state ``x``."""
        return self.core.rhs(t, np.ascontiguousarray(x, dtype=float))

    def jacobian(self, t: float, x: np.ndarray) -> np.ndarray:
        """Dense Jacobian df/dx, shape (n, n)."""
        return self.core.jacobian(t, np.ascontiguousarray(x, dtype=float))

    def states_of_kind(self, *kinds: str) -> list[int]:
        """Indices of the states whose ``state_info`` kind is one of ``kinds`` (position, velocity, internal, state)."""
        return [k for k, info in enumerate(self.state_info) if info["kind"] in kinds]

    def outputs(self, t: float, x: np.ndarray) -> dict[str, float]:
        """The output channels at time ``t`` [s] and state ``x``, by name (SI units, see ``output_units``)."""
        if not self.output_names:
            return {}
        y = self.core.outputs(t, np.ascontiguousarray(x, dtype=float))
        return dict(zip(self.output_names, map(float, y)))

    def outputs_many(self, t: np.ndarray, X: np.ndarray) -> np.ndarray:
        """The output channels at every row of ``X`` (times ``t`` [s]), shape (rows, n_outputs), in one C call."""
        t = np.ascontiguousarray(t, dtype=float)
        X = np.ascontiguousarray(X, dtype=float)
        if not self.output_names:
            return np.zeros((t.size, 0))
        return self.core.outputs_many(t, X)

    def jacobian_sparsity(self):
        """Structural sparsity of the Jacobian as a ``scipy.sparse.csc_matrix`` of ones."""
        from scipy.sparse import csc_matrix

        indptr, indices = self._ext.jacobian_sparsity()
        data = np.ones(len(indices))
        return csc_matrix((data, indices, indptr), shape=(self.n_states, self.n_states))

    def __repr__(self) -> str:
        return f"<{type(self).__name__} {self.name!r}: {self.n_states} states, {len(self.param_names)} parameters>"
