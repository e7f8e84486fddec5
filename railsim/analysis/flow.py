"""The flow of a compiled model and its derivatives, from the variational equations in C.

In: any compiled model (:class:`modelgen.model.CompiledODE`), an initial
state, a time span and optionally one parameter.
Out: :class:`FlowDerivative` — the final state φ_t(x0), the derivative
∂φ/∂x0 (for a periodic orbit over one period: the monodromy matrix) and
∂φ/∂p.  The tangent vectors are integrated together with the state by the
runtime's DOPRI5 loop (``tangent_dopri5``: step control on the state only)
with the generated sparse Jacobian, so no finite differences of the flow
are taken; ∂f/∂p enters as a central difference of the right-hand side.

Where the right-hand side is only piecewise smooth (the damper
characteristics are piecewise linear, so J jumps at their break points) a
step across a break integrates the tangents to first order in the step,
while the state, whose f is continuous, stays accurate: DOPRI5's error
control, which watches the state only, then leaves the tangents less
accurate than ``rtol`` (for the vehicle about 1.6e-5 at rtol 1e-10 and 2e-6
at 1e-12).  With RK4 the derivative is exactly that of the discrete map.

Neutral states are handled by rule: a state whose Jacobian column is
structurally zero (the wheelset spin angles β_w, which have no stiffness)
influences no equation, so ∂φ/∂x_j = e_j for it exactly, and only the
other columns are integrated.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from railsim.errors import InputError, NumericalError
from railsim.model.state_roles import neutral_states


class FlowError(NumericalError):
    """The integration of the flow and its variational equations did not reach the end time."""


@dataclass
class FlowDerivative:
    """φ_t(x0) and its derivatives.

    Attributes
    ----------
    x : numpy.ndarray
        Final state, shape (n,).
    M : numpy.ndarray
        ∂φ/∂x0, shape (n, n); the columns of neutral states are unit vectors.
    dp : numpy.ndarray or None
        ∂φ/∂p of the requested parameter, shape (n,).
    steps, rhs_calls : int
        Accepted DOPRI5 steps and calls of the augmented right-hand side.
    """

    x: np.ndarray
    M: np.ndarray
    dp: np.ndarray | None
    steps: int
    rhs_calls: int


class TangentFlow:
    """φ_t and its derivatives for a compiled model.

    Parameters
    ----------
    model : CompiledODE
        The model; its parameters are those of the flow unless a call passes ``p``.
    method : {"dopri5", "rk4"}
        ``dopri5``: adaptive, with the tolerances below.  ``rk4``: the
        classical fixed-step scheme with the largest step ``dt`` that divides
        the time span into whole steps; then φ is the flow of the RK4 map,
        the one a fixed-step simulation follows (for stiff models such as the
        vehicle, whose stable step is set by fast damper states, it is also
        the cheaper one).
    rtol, atol : float
        DOPRI5 tolerances of the state (the tangent vectors follow the same
        steps).
    dt : float
        Largest RK4 step [s].
    max_steps : int
        Bound on the attempted steps of one integration.
    """

    def __init__(
        self,
        model,
        *,
        method: str = "dopri5",
        rtol: float = 1e-10,
        atol: float | None = None,
        dt: float = 1e-4,
        max_steps: int = 2_000_000,
    ) -> None:
        if method not in ("dopri5", "rk4"):
            raise InputError(f"TangentFlow: method must be dopri5 or rk4, got {method!r}")
        if not dt > 0:
            raise InputError(f"TangentFlow: dt must be positive, got {dt!r}")
        self.model = model
        self.n = model.n_states
        self.neutral = neutral_states(model)
        excluded = set(self.neutral)
        self.keep = np.array([k for k in range(self.n) if k not in excluded], dtype=int)
        self.method = method
        self.rtol = rtol
        self.atol = 1e-3 * rtol if atol is None else atol
        self.dt = dt
        self.max_steps = max_steps
        self.p = model.p

    def _p(self, p) -> np.ndarray:
        return self.p if p is None else self.model.vector(p)

    def param_step(self, name: str, p=None) -> float:
        """Difference step of parameter ``name`` for ∂f/∂p: 1e-6 of its magnitude (at least 1e-9)."""
        return 1e-6 * max(abs(float(self._p(p)[self.model.param_names.index(name)])), 1e-3)

    def __call__(self, x0, t0: float, t1: float, *, param: str | None = None, p=None) -> FlowDerivative:
        """Integrate from (t0, x0) to t1 with the derivatives by x0 (and by ``param``), parameters ``p``
        (a vector or a mapping of overrides; None: the flow's).

        Raises
        ------
        FlowError
            When the integration stops early (non-finite values, step size).
        """
        x0 = np.asarray(x0, dtype=float)
        m = self.keep.size
        k = m + (param is not None)
        Y0 = np.zeros((self.n, k))
        Y0[self.keep, np.arange(m)] = 1.0
        pv = self._p(p)
        p_index = -1 if param is None else self.model.param_names.index(param)
        p_step = self.param_step(param, pv) if param is not None else 0.0
        if self.method == "rk4":
            steps = self._rk4_steps(t1 - t0)
            r = self.model.core.tangent_rk4(
                t0, x0, Y0, (t1 - t0) / steps, steps, param=p_index, param_step=p_step, p=pv
            )
            if r["steps"] < steps:
                raise FlowError(f"variational equations became non-finite at t = {r['t']:.6g} s")
            calls = 4 * steps
        else:
            r = self.model.core.tangent_dopri5(
                t0,
                x0,
                Y0,
                t1,
                rtol=self.rtol,
                atol=self.atol,
                param=p_index,
                param_step=p_step,
                max_steps=self.max_steps,
                p=pv,
            )
            if r["status"] != 0:
                raise FlowError(f"variational equations stopped at t = {r['t']:.6g} s: {r['message']}")
            steps, calls = r["steps"], r["rhs_calls"]
        M = np.eye(self.n)
        M[:, self.keep] = r["Y"][:, :m]
        dp = r["Y"][:, m].copy() if param is not None else None
        return FlowDerivative(r["x"], M, dp, steps, calls)

    def _rk4_steps(self, span: float) -> int:
        """Number of RK4 steps: the fewest of at most ``dt`` that divide ``span`` into whole steps."""
        steps = max(1, int(np.ceil(span / self.dt - 1e-9)))
        if steps > self.max_steps:
            raise FlowError(f"RK4 over {span:g} s needs {steps} steps of at most {self.dt:g} s")
        return steps

    def trajectory(self, x0, t0: float, t1: float, *, samples: int = 400, p=None) -> np.ndarray:
        """The states from t0 to t1 (no derivatives), by the same integrator: every RK4 step, or ``samples``
        rows of DOPRI5's dense output; the last row is φ(t1)."""
        x0 = np.asarray(x0, dtype=float)
        if self.method == "rk4":
            steps = self._rk4_steps(t1 - t0)
            _, X, taken = self.model.core.rk4(t0, x0, (t1 - t0) / steps, steps, 1, self._p(p))
            ok = taken == steps
        else:
            r = self.model.core.dopri5(
                t0, x0, t1, rtol=self.rtol, atol=self.atol, out_dt=(t1 - t0) / samples, p=self._p(p)
            )
            X, ok = r["x"], r["status"] == 0
        if not ok:
            raise FlowError(f"the flow stopped early between t = {t0:.6g} and {t1:.6g} s (non-finite or step size)")
        return X

    def final_state(self, x0, t0: float, t1: float, *, p=None) -> np.ndarray:
        """φ(t1) alone (no derivatives), by the same integrator."""
        return self.trajectory(x0, t0, t1, samples=1, p=p)[-1]

    def monodromy(self, x0, period: float, t0: float = 0.0, *, p=None) -> np.ndarray:
        """∂φ_T/∂x0 over one period T (the monodromy matrix of a periodic orbit through x0)."""
        return self(x0, t0, t0 + period, p=p).M
