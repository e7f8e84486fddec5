"""The Python face of a compiled model: names, parameters, RHS, Jacobian.

In: a loaded model library produced by :mod:`modelgen.build`.
Out: :class:`CompiledODE` with ``state_names``, ``param_names``, ``params``
(the model's parameter values, read only), ``p`` (the same as a vector),
``rhs(t, x, p=None)`` and ``jacobian(t, x, p=None)``.  Parameters are inputs,
not state: every compiled function takes the parameter vector of its call,
and ``with_params(...)`` is a new model value with other parameters (it
shares the compiled code and its tables: no rebuild, no copy of them).
"""

from __future__ import annotations

import copy
from collections.abc import Iterator, Mapping
from typing import TYPE_CHECKING

import numpy as np

from modelgen.errors import ModelInputError, UnknownNameError

if TYPE_CHECKING:
    from modelgen._runtime import Library


class Parameters(Mapping[str, float]):
    """The named, read-only parameter values of a model.

    ``params["V"]`` reads a value; there is no assignment: a model with other
    parameters is ``model.with_params(V=...)``, and a call with other
    parameters passes ``p=`` (see :meth:`CompiledODE.vector`).  Unknown names
    raise ``KeyError`` naming the parameter.
    """

    def __init__(self, vector: np.ndarray, names: list[str], owner: str) -> None:
        self._vector = vector
        self._index = {n: i for i, n in enumerate(names)}
        self._owner = owner

    def _position(self, key: str) -> int:
        try:
            return self._index[key]
        except KeyError:
            raise UnknownNameError(f"model {self._owner!r} has no parameter {key!r}") from None

    def __getitem__(self, key: str) -> float:
        return float(self._vector[self._position(key)])

    def __setitem__(self, key: str, value: float) -> None:
        raise TypeError(
            f"the parameters of model {self._owner!r} are inputs, not state: use model.with_params({key}=...) "
            "for a model with another value, or pass p= to one call"
        )

    def __iter__(self) -> Iterator[str]:
        return iter(self._index)

    def __len__(self) -> int:
        return len(self._index)

    def __repr__(self) -> str:
        inner = ", ".join(f"{k}={self[k]:.6g}" for k in self._index)
        return f"Parameters({inner})"

    def vector(self) -> np.ndarray:
        """A copy of the parameter vector in model order."""
        return np.array(self._vector, dtype=float)


class CompiledODE:
    """A compiled explicit ODE system ``dx/dt = f(t, x; p)``.

    Parameters
    ----------
    library : modelgen._runtime.Library
        The loaded model library (from :func:`modelgen.build.cached_build`);
        its metadata gives the names, units and roles.
    defaults : mapping of str to float, optional
        Initial parameter values (others start at 0).
    """

    def __init__(self, library: Library, defaults: Mapping[str, float] | None = None) -> None:
        self.library = library
        self.core = library.new()
        meta = library.metadata
        if not hasattr(self, "metadata"):  # a subclass may have set its own (the library's with runtime values)
            #: What the library says about the model (names, state roles, declared bodies, outputs).
            self.metadata: dict = meta
        self.name: str = meta["name"]
        self.fingerprint: str = meta["fingerprint"]
        self.state_names: list[str] = list(meta["states"])
        self.param_names: list[str] = list(meta["parameters"])
        self._param_index = {n: i for i, n in enumerate(self.param_names)}
        self._set_vector(self._overridden(np.zeros(len(self.param_names)), defaults or {}))
        self._state_index = {n: i for i, n in enumerate(self.state_names)}
        #: Role of every state (name, kind, body, dof, unit, spin) from the derivation (see
        #: :func:`modelgen.generated.state_info`); a model without it (``build_ode``) has kind ``state``.
        self.state_info: list[dict] = meta.get("state_info") or [
            {"name": n, "kind": "state", "body": "", "dof": "", "unit": "", "spin": False} for n in self.state_names
        ]
        #: Per output channel of the generated ``outputs`` function: name, SI unit, description, quantity,
        #: body, side and element (see :class:`modelgen.system.OutputChannel`).
        self.output_info: list[dict] = [dict(o) for o in meta["outputs"]]
        self.output_names: list[str] = [o["name"] for o in self.output_info]
        self.output_units: list[str] = [o["unit"] for o in self.output_info]
        self.output_descriptions: list[str] = [o["description"] for o in self.output_info]

    # -- parameters: inputs, not state ------------------------------------------
    def _set_vector(self, vector: np.ndarray) -> None:
        v = np.array(vector, dtype=float)
        v.setflags(write=False)
        self.p = v
        self.params = Parameters(v, self.param_names, self.name)

    def _overridden(self, base: np.ndarray, overrides: Mapping[str, float]) -> np.ndarray:
        """``base`` with ``overrides`` by name, each checked finite."""
        v = np.array(base, dtype=float)
        for key, value in overrides.items():
            try:
                k = self._param_index[key]
            except KeyError:
                raise UnknownNameError(f"model {self.name!r} has no parameter {key!r}") from None
            x = float(value)
            if not np.isfinite(x):
                raise ModelInputError(f"parameter {key!r} of model {self.name!r} must be finite, got {value!r}")
            v[k] = x
        return v

    def vector(self, p=None) -> np.ndarray:
        """The parameter vector of a call: this model's (``p`` None), its values with ``p``'s overrides (a
        mapping by name), or ``p`` itself (a vector of ``len(param_names)`` numbers)."""
        if p is None:
            return self.p
        if isinstance(p, Mapping):
            return self._overridden(self.p, p)
        v = np.asarray(p, dtype=float).ravel()
        if v.shape != self.p.shape:
            raise ModelInputError(f"p must have {self.p.size} entries (model {self.name!r}), got {v.size}")
        return v

    def with_params(self, params: Mapping[str, float] | None = None, **overrides: float):
        """A new model value with these parameters changed (by name, SI units); this one is unchanged.

        The new model shares the compiled code and its runtime tables (cheap:
        no rebuild, no copy of the tables).
        """
        other = copy.copy(self)
        other._set_vector(self._overridden(self.p, {**dict(params or {}), **overrides}))
        return other

    @property
    def n_states(self) -> int:
        """Number of states."""
        return len(self.state_names)

    def state_index(self, name: str) -> int:
        """Position of state ``name`` in the state vector."""
        try:
            return self._state_index[name]
        except KeyError:
            raise UnknownNameError(f"model {self.name!r} has no state {name!r}") from None

    def rhs(self, t: float, x: np.ndarray, p=None) -> np.ndarray:
        """Right-hand side dx/dt at time ``t`` [s] and state ``x`` (parameters ``p``: see :meth:`vector`)."""
        return self.core.rhs(t, np.ascontiguousarray(x, dtype=float), self.vector(p))

    def jacobian(self, t: float, x: np.ndarray, p=None) -> np.ndarray:
        """Dense Jacobian df/dx, shape (n, n) (parameters ``p``: see :meth:`vector`)."""
        return self.core.jacobian(t, np.ascontiguousarray(x, dtype=float), self.vector(p))

    def states_of_kind(self, *kinds: str) -> list[int]:
        """Indices of the states whose ``state_info`` kind is one of ``kinds`` (position, velocity, internal, state)."""
        return [k for k, info in enumerate(self.state_info) if info["kind"] in kinds]

    def outputs(self, t: float, x: np.ndarray) -> dict[str, float]:
        """The output channels at time ``t`` [s] and state ``x``, by name (SI units, see ``output_units``)."""
        if not self.output_names:
            return {}
        y = self.core.outputs(t, np.ascontiguousarray(x, dtype=float), self.p)
        return dict(zip(self.output_names, map(float, y)))

    def outputs_many(self, t: np.ndarray, X: np.ndarray) -> np.ndarray:
        """The output channels at every row of ``X`` (times ``t`` [s]), shape (rows, n_outputs), in one C call."""
        t = np.ascontiguousarray(t, dtype=float)
        X = np.ascontiguousarray(X, dtype=float)
        if not self.output_names:
            return np.zeros((t.size, 0))
        return self.core.outputs_many(t, X, self.p)

    def jacobian_sparsity(self):
        """Structural sparsity of the Jacobian as a ``scipy.sparse.csc_matrix`` of ones."""
        from scipy.sparse import csc_matrix

        indptr, indices = self.library.jacobian_sparsity()
        data = np.ones(len(indices))
        return csc_matrix((data, indices, indptr), shape=(self.n_states, self.n_states))

    def __repr__(self) -> str:
        return f"<{type(self).__name__} {self.name!r}: {self.n_states} states, {len(self.param_names)} parameters>"
