"""Explicit first-order systems and their exact Jacobian.

An :class:`ExplicitSystem` is ``dx/dt = f(t, x; p)`` written as an ordered
list of intermediate definitions ``w_k = e_k(t, x, p, w_<k)`` followed by the
right-hand sides ``f_i(t, x, p, w)``.  Keeping the intermediates (element
forces, creepages, normal loads, ...) instead of substituting them keeps the
expressions small; the Jacobian is then accumulated in forward mode over
that chain, so its code grows linearly with the model.

In: states, parameters, intermediates, right-hand sides (SymPy).
Out: :class:`JacobianChain` — gradient intermediates and the non-zero
entries of ``df/dx`` with their structural sparsity pattern.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, field

import sympy as sp


@dataclass
class OutputChannel:
    """A named quantity computed from the state for the engineer (not integrated).

    Attributes
    ----------
    name : str
        Channel name (a C identifier), e.g. ``Q_L1``.
    expr : sympy.Expr
        Its definition in terms of the time, states, parameters and the
        system's intermediates.
    unit : str
        SI unit, e.g. ``N`` or ``m/s^2`` (``1`` for ratios and flags).
    description : str
        What it is, in the paper's terms.
    quantity : str
        What kind of quantity it is, for the analyses that select channels
        (for a vehicle one of :data:`modelgen.outputs.OUTPUT_QUANTITIES`; "" when not said).
    body : str
        The body it belongs to (the wheelset of a wheel channel, the body of
        an acceleration), or "".
    side : str
        ``L`` or ``R`` for a wheel channel, else "".
    element : str
        The suspension element of an element channel, else "".
    """

    name: str
    expr: sp.Expr
    unit: str = ""
    description: str = ""
    quantity: str = ""
    body: str = ""
    side: str = ""
    element: str = ""

    def info(self) -> dict:
        """The channel's metadata (everything but the expression), as stored in the compiled module."""
        return {
            "name": self.name,
            "unit": self.unit,
            "description": self.description,
            "quantity": self.quantity,
            "body": self.body,
            "side": self.side,
            "element": self.element,
        }


@dataclass
class ExplicitSystem:
    """An explicit ODE system ``dx/dt = f(t, x; p)``.

    Attributes
    ----------
    name : str
        Identifier of the system (a valid C/Python identifier).
    states : list of sympy.Symbol
        State variables, in state-vector order.
    params : list of sympy.Symbol
        Runtime parameters, in parameter-vector order.
    rhs : list of sympy.Expr
        One right-hand side per state.
    intermediates : list of (sympy.Symbol, sympy.Expr)
        Ordered definitions used by ``rhs`` (each may use earlier ones).
    time : sympy.Symbol
        The independent variable.
    outputs : list of OutputChannel
        Output channels computed by the generated ``outputs`` function
        (element forces, wheel loads, ...), in channel order.
    """

    name: str
    states: list[sp.Symbol]
    params: list[sp.Symbol]
    rhs: list[sp.Expr]
    intermediates: list[tuple[sp.Symbol, sp.Expr]] = field(default_factory=list)
    time: sp.Symbol = field(default_factory=lambda: sp.Symbol("t", real=True))
    outputs: list[OutputChannel] = field(default_factory=list)

    def __post_init__(self) -> None:
        if len(self.rhs) != len(self.states):
            raise ValueError(f"system {self.name!r}: {len(self.rhs)} right-hand sides for {len(self.states)} states")
        names = [str(s) for s in (*self.states, *self.params, *(w for w, _ in self.intermediates))]
        seen: set[str] = set()
        for n in names:
            if n in seen:
                raise ValueError(f"system {self.name!r}: the name {n!r} is used twice")
            seen.add(n)
        known = set(self.states) | set(self.params) | {self.time}
        for w, e in self.intermediates:
            unknown = e.free_symbols - known
            if unknown:
                bad = ", ".join(sorted(map(str, unknown)))
                raise ValueError(f"system {self.name!r}: intermediate {w} uses undefined symbols {bad}")
            known.add(w)
        for s, e in zip(self.states, self.rhs):
            unknown = sp.sympify(e).free_symbols - known
            if unknown:
                bad = ", ".join(sorted(map(str, unknown)))
                raise ValueError(f"system {self.name!r}: rhs of {s} uses undefined symbols {bad}")
        channels: set[str] = set()
        for o in self.outputs:
            if o.name in channels:
                raise ValueError(f"system {self.name!r}: the output channel {o.name!r} is defined twice")
            channels.add(o.name)
            unknown = sp.sympify(o.expr).free_symbols - known
            if unknown:
                bad = ", ".join(sorted(map(str, unknown)))
                raise ValueError(f"system {self.name!r}: output {o.name} uses undefined symbols {bad}")

    @property
    def state_names(self) -> list[str]:
        """Names of the states, in order."""
        return [str(s) for s in self.states]

    @property
    def param_names(self) -> list[str]:
        """Names of the parameters, in order."""
        return [str(p) for p in self.params]

    def fingerprint(self) -> str:
        """SHA-256 of the symbolic content (order-sensitive, deterministic)."""
        h = hashlib.sha256()
        h.update(self.name.encode())
        for part in (self.states, self.params, [self.time]):
            h.update(b"|" + ",".join(sp.srepr(s) for s in part).encode())
        for w, e in self.intermediates:
            h.update(b"|" + sp.srepr(w).encode() + b"=" + sp.srepr(e).encode())
        for e in self.rhs:
            h.update(b"|" + sp.srepr(sp.sympify(e)).encode())
        for o in self.outputs:
            h.update(f"|out {o.name} [{o.unit}] {o.description}=".encode() + sp.srepr(sp.sympify(o.expr)).encode())
        return h.hexdigest()

    @property
    def output_names(self) -> list[str]:
        """Names of the output channels, in order."""
        return [o.name for o in self.outputs]


@dataclass
class JacobianChain:
    """Forward-mode Jacobian of an :class:`ExplicitSystem`.

    Attributes
    ----------
    gradients : list of (sympy.Symbol, sympy.Expr)
        Definitions ``dw_k/dx_j`` in evaluation order (after the system's
        own intermediates).
    entries : dict of (int, int) to sympy.Expr
        Structurally non-zero entries ``J[i, j] = df_i/dx_j``.
    """

    gradients: list[tuple[sp.Symbol, sp.Expr]]
    entries: dict[tuple[int, int], sp.Expr]

    def sparsity_csc(self, n: int) -> tuple[list[int], list[int]]:
        """Structural pattern in compressed sparse column form (indptr, indices)."""
        cols: list[list[int]] = [[] for _ in range(n)]
        for i, j in sorted(self.entries, key=lambda ij: (ij[1], ij[0])):
            cols[j].append(i)
        indptr = [0]
        indices: list[int] = []
        for c in cols:
            indices.extend(c)
            indptr.append(len(indices))
        return indptr, indices


def _partials(expr: sp.Expr, symbols: list[sp.Symbol]) -> list[tuple[sp.Symbol, sp.Expr]]:
    out = []
    for s in symbols:
        d = sp.diff(expr, s)
        if d != 0:
            out.append((s, d))
    return out


def jacobian_chain(system: ExplicitSystem) -> JacobianChain:
    """Accumulate ``df/dx`` in forward mode over the intermediate chain.

    Each intermediate ``w`` gets a sparse gradient ``{j: dw/dx_j}``; entries
    that are themselves non-trivial become new named intermediates
    (``d_<w>__<state>``) so that later expressions refer to them by name.
    """
    state_index = {s: j for j, s in enumerate(system.states)}
    grad: dict[sp.Symbol, dict[int, sp.Expr]] = {}
    gradients: list[tuple[sp.Symbol, sp.Expr]] = []

    def gradient_of(expr: sp.Expr) -> dict[int, sp.Expr]:
        syms = sorted((s for s in expr.free_symbols if s in state_index or s in grad), key=lambda s: s.name)
        acc: dict[int, sp.Expr] = {}
        for s, d in _partials(expr, syms):
            if s in state_index:
                j = state_index[s]
                acc[j] = acc.get(j, sp.S.Zero) + d
            else:
                for j, g in grad[s].items():
                    acc[j] = acc.get(j, sp.S.Zero) + d * g
        return {j: v for j, v in sorted(acc.items()) if v != 0}

    for w, e in system.intermediates:
        g = gradient_of(e)
        named: dict[int, sp.Expr] = {}
        for j, v in g.items():
            if v.is_Number or v.is_Symbol:
                named[j] = v
            else:
                sym = sp.Symbol(f"d_{w.name}__{system.states[j].name}", real=True)
                gradients.append((sym, v))
                named[j] = sym
        if named:
            grad[w] = named

    entries: dict[tuple[int, int], sp.Expr] = {}
    for i, f in enumerate(system.rhs):
        for j, v in gradient_of(sp.sympify(f)).items():
            entries[(i, j)] = v
    return JacobianChain(gradients=gradients, entries=entries)
