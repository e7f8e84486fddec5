"""Periodic orbits of compiled models: shooting, Floquet multipliers and continuation.

In: any compiled model (the vehicle, or one built with ``modelgen.build_ode``),
a point near a periodic orbit, and for continuation a parameter and the
range to follow it over.
Out: :class:`PeriodicOrbit` (a converged orbit with its period, Floquet
multipliers and amplitudes) and :class:`PeriodicBranch` (a family of orbits
over the parameter, with stability, folds and other bifurcations).

Method (single shooting; Seydel, *Practical Bifurcation and Stability
Analysis*, 3rd ed., Springer 2010, ch. 7; Kuznetsov, *Elements of Applied
Bifurcation Theory*, 3rd ed., 2004, §10.3):

- Unknowns: a point x0 on the orbit, the period T (free for an autonomous
  system, fixed for a forced one) and the parameter μ.  Equations:
  φ_T(x0; μ) − x0 = 0 and, for an autonomous system, the phase condition
  ⟨f(x_ref), x0 − x_ref⟩ = 0 (x_ref: the previous orbit's point).
- The Jacobian of these equations needs the monodromy matrix M = ∂φ_T/∂x0,
  which comes from the variational equations integrated in C with the
  generated Jacobian (:class:`railsim.analysis.flow.TangentFlow`), with
  ∂φ_T/∂T = f(φ_T) and ∂φ_T/∂μ from the same integration.
- Newton's method at fixed μ finds the first orbit; pseudo-arclength
  continuation (predictor along the tangent of the solution curve, corrector
  orthogonal to it) follows the family around folds, where the tangent's μ
  component changes sign; folds are refined by Brent's method on the
  arclength.
- The eigenvalues of M are the Floquet multipliers.  The trivial one (of an
  autonomous system) belongs to the direction f(x0) along the orbit and is
  identified by its eigenvector; the orbit is stable when every other
  multiplier lies inside the unit circle.  A multiplier leaving it through
  +1 is a fold (or branch point), through −1 a period doubling, as a complex
  pair a torus (Neimark–Sacker) bifurcation.
- Neutral states (structurally zero Jacobian columns, such as the wheelset
  spin angles β_w, which drift and never repeat) are left out of the
  periodicity conditions by rule; each contributes an exact multiplier 1,
  reported among the multipliers.

Variables are scaled: each state by its amplitude on the first orbit
(floored at 1e-3 of the largest), the period by the first period and the
parameter by the length of the requested range, so that tolerances and
arclength steps mean the same for every model.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass, field

import numpy as np

from railsim.analysis.flow import FlowError, TangentFlow
from railsim.errors import InputError, NumericalError, UnknownNameError
from railsim.units import kmh


class ContinuationError(NumericalError):
    """Shooting or continuation could not proceed (one-line reason)."""


@dataclass
class PeriodicOrbit:
    """A periodic orbit found by shooting.

    Attributes
    ----------
    param : float
        Value of the continuation parameter (NaN when none was given).
    period : float
        Period [s].
    state : numpy.ndarray
        A point on the orbit, shape (n,).
    multipliers : numpy.ndarray
        Floquet multipliers (complex, shape (n,)), largest modulus first,
        the trivial one and those of neutral states included.
    trivial : int
        Index of the trivial multiplier in ``multipliers`` (−1 for a forced
        orbit, which has none).
    n_neutral : int
        Number of neutral states (each adds a multiplier exactly 1).
    amplitude : numpy.ndarray
        Half the peak-to-peak value of every state over one period, shape (n,).
    residual : float
        Scaled residual of the periodicity conditions at convergence.
    """

    param: float
    period: float
    state: np.ndarray
    multipliers: np.ndarray
    trivial: int
    n_neutral: int
    amplitude: np.ndarray
    residual: float = 0.0

    def nontrivial_multipliers(self) -> np.ndarray:
        """The multipliers other than the trivial one and those of neutral states."""
        return _nontrivial(self.multipliers, self.trivial, self.n_neutral)

    @property
    def stable(self) -> bool:
        """Whether every non-trivial multiplier lies inside the unit circle."""
        mu = self.nontrivial_multipliers()
        return bool(mu.size == 0 or np.max(np.abs(mu)) < 1.0)

    @property
    def frequency(self) -> float:
        """1 / period [Hz]."""
        return 1.0 / self.period


@dataclass
class Bifurcation:
    """A change of stability between two consecutive points of a branch."""

    kind: str  # "fold", "branch-point", "period-doubling" or "torus"
    param: float  # estimated parameter value
    index: int  # the branch point after which it occurs
    multiplier: complex  # the crossing multiplier at the point after it


@dataclass
class PeriodicBranch:
    """A family of periodic orbits over a parameter.

    Attributes
    ----------
    param_name : str
        The continuation parameter.
    state_names : list of str
        Names of the states (columns of ``amplitude``, ``states``, ``multipliers``).
    param, period : numpy.ndarray
        Parameter value and period of each point.
    amplitude : numpy.ndarray
        Per point and state, half the peak-to-peak value over the orbit.
    multipliers : numpy.ndarray
        Per point the Floquet multipliers (complex, points × states), largest
        modulus first, trivial and neutral ones included.
    stable : numpy.ndarray
        Stability of each point (bool).
    states : numpy.ndarray
        A point on each orbit (points × states).
    folds : numpy.ndarray
        Parameter values of the (refined) folds.
    fold_orbits : list of PeriodicOrbit
        The orbits at the folds.
    bifurcations : list of Bifurcation
        Every stability change along the branch.
    status, message : str
        Why the continuation stopped (``range``, ``max-points``, ``folds``,
        ``step-size``, ``collapsed``, ``period``).
    """

    param_name: str
    state_names: list[str]
    param: np.ndarray
    period: np.ndarray
    amplitude: np.ndarray
    multipliers: np.ndarray
    stable: np.ndarray
    states: np.ndarray
    folds: np.ndarray = field(default_factory=lambda: np.zeros(0))
    fold_orbits: list[PeriodicOrbit] = field(default_factory=list)
    bifurcations: list[Bifurcation] = field(default_factory=list)
    trivial: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int))
    n_neutral: int = 0
    status: str = ""
    message: str = ""

    def __len__(self) -> int:
        return int(self.param.size)

    def orbit(self, i: int) -> PeriodicOrbit:
        """Point ``i`` of the branch as a :class:`PeriodicOrbit`."""
        return PeriodicOrbit(
            float(self.param[i]),
            float(self.period[i]),
            self.states[i],
            self.multipliers[i],
            int(self.trivial[i]),
            self.n_neutral,
            self.amplitude[i],
        )

    def dof_amplitude(self, name: str) -> np.ndarray:
        """Amplitude of state ``name`` along the branch."""
        return self.amplitude[:, self.state_names.index(name)]


def _nontrivial(multipliers: np.ndarray, trivial: int, n_neutral: int) -> np.ndarray:
    """Drop the trivial multiplier and n_neutral multipliers equal to 1 (the neutral states')."""
    mu = np.delete(multipliers, trivial) if trivial >= 0 else multipliers.copy()
    for _ in range(n_neutral):
        k = int(np.argmin(np.abs(mu - 1.0)))
        mu = np.delete(mu, k)
    return mu


# ---------------------------------------------------------------------------
# the shooting equations
# ---------------------------------------------------------------------------


class _Shooting:
    """Residual and Jacobian of the periodicity conditions in scaled variables.

    U = [x0[keep] / D, T / T_s (autonomous only), μ / μ_s (with a parameter)].
    G(U) = [(φ_T(x0) − x0)[keep] / D, phase (autonomous only)].
    """

    def __init__(self, model, flow: TangentFlow, x_base, scale, period_scale, param, param_scale, forced_period, t0):
        self.model, self.flow = model, flow
        self.keep = flow.keep
        self.x_base = np.array(x_base, dtype=float)
        self.D = scale
        self.T_s = period_scale
        self.param, self.mu_s = param, param_scale
        self.forced = forced_period
        self.t0 = t0
        self.x_ref = self.x_base.copy()
        self.g = np.zeros(self.keep.size)
        #: The parameters of the orbits: the flow's, with the continuation parameter set per evaluation.
        self.k_param = None if param is None else model.param_names.index(param)
        self.current = flow.p

    def vector(self, mu: float) -> np.ndarray:
        """The parameter vector with the continuation parameter at ``mu``."""
        if self.k_param is None:
            return self.current
        v = np.array(self.flow.p, dtype=float)
        v[self.k_param] = mu
        return v

    @property
    def autonomous(self) -> bool:
        return self.forced is None

    @property
    def n_x(self) -> int:
        """Unknowns that are (scaled) states."""
        return self.keep.size

    def pack(self, x0, T, mu) -> np.ndarray:
        parts = [np.asarray(x0)[self.keep] / self.D]
        if self.autonomous:
            parts.append([T / self.T_s])
        if self.param is not None:
            parts.append([mu / self.mu_s])
        return np.concatenate(parts)

    #: Extra scale of the state unknowns (multiple shooting: sqrt of the arcs).
    s = 1.0

    def unpack(self, U) -> tuple[np.ndarray, float, float]:
        """The orbit's first point, its period and the parameter from the unknowns."""
        k = self.keep.size
        x = self.x_base.copy()
        x[self.keep] = U[:k] * self.D * self.s
        T = U[self.n_x] * self.T_s if self.autonomous else self.forced
        mu = U[-1] * self.mu_s if self.param is not None else np.nan
        return x, float(T), float(mu)

    def set_reference(self, x_ref) -> None:
        """The phase condition ⟨f(x_ref), x0 − x_ref⟩ = 0 (scaled, unit normal)."""
        self.x_ref = np.array(x_ref, dtype=float)
        if self.autonomous:
            f = self.model.rhs(self.t0, self.x_ref, self.current)[self.keep] / self.D
            norm = np.linalg.norm(f)
            if not norm > 0:
                raise ContinuationError("the reference point is an equilibrium (f = 0): not on a periodic orbit")
            self.g = f / norm

    def evaluate(self, U):
        """G(U), its Jacobian ∂G/∂U (all columns) and the monodromy matrix at U."""
        x0, T, mu = self.unpack(U)
        if self.param is not None:
            self.current = self.vector(mu)
        if not T > 0:
            raise ContinuationError(f"the period became non-positive ({T:g} s)")
        fl = self.flow(x0, self.t0, self.t0 + T, param=self.param, p=self.current)
        keep, D = self.keep, self.D
        m = keep.size
        G = [(fl.x - x0)[keep] / D]
        cols = [(fl.M[np.ix_(keep, keep)] * D[None, :] - np.diag(D)) / D[:, None]]
        if self.autonomous:
            fT = self.model.rhs(self.t0 + T, fl.x, self.current)
            cols.append((fT[keep] / D * self.T_s)[:, None])
        if self.param is not None:
            cols.append((fl.dp[keep] / D * self.mu_s)[:, None])
        GU = np.hstack(cols)
        if self.autonomous:
            G.append([self.g @ (U[:m] - self.x_ref[keep] / D)])
            GU = np.vstack([GU, np.concatenate([self.g, np.zeros(GU.shape[1] - m)])])
        return np.concatenate(G), GU, fl.M


class _MultipleShooting(_Shooting):
    """Multiple shooting: the period cut into ``segments`` arcs, each integrated on its own.

    U = [x_0[keep] / D, ..., x_{m-1}[keep] / D, T / T_s (autonomous), μ / μ_s];
    G = [(φ_{T/m}(x_j) − x_{j+1})[keep] / D for j = 0..m−1 (x_m = x_0), phase on x_0].
    An arc is 1/m of the orbit, so an unstable orbit's growth over it is the
    m-th root of its multiplier's: Newton's method converges on orbits whose
    multipliers (60 and more on the vehicle's unstable hunting branches)
    make single shooting ill-conditioned.  The monodromy matrix is the
    product of the arcs' (Floquet multipliers as before).
    """

    def __init__(self, *args, segments: int, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        if segments < 2:
            raise InputError(f"multiple shooting needs at least 2 segments, got {segments}")
        self.m = segments
        # the m state blocks are scaled by 1/sqrt(m) as well, so that the arclength measures a change of
        # the orbit as single shooting does, not m times over
        self.s = float(np.sqrt(segments))

    @property
    def n_x(self) -> int:
        return self.m * self.keep.size

    def _times(self, T: float) -> list[tuple[float, float]]:
        return [(self.t0 + j * T / self.m, self.t0 + (j + 1) * T / self.m) for j in range(self.m)]

    def pack(self, x0, T, mu) -> np.ndarray:
        """The unknowns of the orbit through x0: the arcs' starts from the flow of x0 over one period T."""
        points = [np.asarray(x0, dtype=float)]
        for a, b in self._times(T)[:-1]:
            points.append(self.flow.final_state(points[-1], a, b, p=self.vector(mu)))
        parts = [pt[self.keep] / (self.D * self.s) for pt in points]
        if self.autonomous:
            parts.append([T / self.T_s])
        if self.param is not None:
            parts.append([mu / self.mu_s])
        return np.concatenate(parts)

    def points(self, U) -> list[np.ndarray]:
        """The arcs' start states."""
        k = self.keep.size
        out = []
        for j in range(self.m):
            x = self.x_base.copy()
            x[self.keep] = U[j * k : (j + 1) * k] * self.D * self.s
            out.append(x)
        return out

    def evaluate(self, U):
        x0, T, mu = self.unpack(U)
        if self.param is not None:
            self.current = self.vector(mu)
        if not T > 0:
            raise ContinuationError(f"the period became non-positive ({T:g} s)")
        keep, D, k, m = self.keep, self.D, self.keep.size, self.m
        xs = self.points(U)
        width = U.size
        GU = np.zeros((m * k + (1 if self.autonomous else 0), width))
        G = np.zeros(GU.shape[0])
        M = np.eye(self.model.n_states)
        for j, (a, b) in enumerate(self._times(T)):
            fl = self.flow(xs[j], a, b, param=self.param, p=self.current)
            nxt = (j + 1) % m
            rows = slice(j * k, (j + 1) * k)
            G[rows] = (fl.x - xs[nxt])[keep] / D
            GU[rows, j * k : (j + 1) * k] += fl.M[np.ix_(keep, keep)] * D[None, :] / D[:, None] * self.s
            GU[rows, nxt * k : (nxt + 1) * k] -= self.s * np.eye(k)
            col = m * k
            if self.autonomous:
                # dφ/dT: the arc ends later by 1/m and (autonomous) starts later by j/m without changing
                fT = self.model.rhs(b, fl.x, self.current)
                GU[rows, col] = fT[keep] / D * self.T_s / m
                col += 1
            if self.param is not None:
                GU[rows, col] = fl.dp[keep] / D * self.mu_s
            M = fl.M @ M
        if self.autonomous:
            G[-1] = self.g @ (self.s * U[:k] - self.x_ref[keep] / D)
            GU[-1, :k] = self.s * self.g
        return G, GU, M


@dataclass
class _Point:
    U: np.ndarray
    G: float  # residual norm
    GU: np.ndarray
    M: np.ndarray
    iterations: int


def _newton(sh: _Shooting, U, *, tol: float, max_iter: int, fix_param: bool, border=None) -> _Point:
    """Newton's method on G(U) = 0 (μ fixed, or with the arclength row border = (τ, U_pred)).

    Converged when the scaled residual is below ``tol``, or below 100 ``tol``
    and no longer halving (the floor set by the integration tolerance).
    """
    U = np.array(U, dtype=float)
    previous = np.inf
    for it in range(max_iter + 1):
        G, GU, M = sh.evaluate(U)
        H, A = G, GU
        if fix_param and sh.param is not None:
            A = GU[:, :-1]
        if border is not None:
            tau, U_pred = border
            H = np.append(G, tau @ (U - U_pred))
            A = np.vstack([GU, tau])
        res = float(np.max(np.abs(H)))
        if not np.isfinite(res):
            raise ContinuationError("non-finite residual")
        if res < tol or (res < 100 * tol and res > 0.5 * previous):
            # converged, or at the noise floor of the integration (no more progress within 100 tol)
            return _Point(U, res, GU, M, it)
        if it == max_iter:
            break
        previous = res
        try:
            dU = np.linalg.solve(A, -H)
        except np.linalg.LinAlgError:
            raise ContinuationError("singular shooting Jacobian") from None
        big = float(np.max(np.abs(dU[: sh.n_x])))
        if big > 0.5:  # damped: at most half an amplitude per state and iteration
            dU *= 0.5 / big
        if fix_param and sh.param is not None:
            U[:-1] += dU
        else:
            U += dU
    raise ContinuationError(f"Newton did not converge in {max_iter} iterations (scaled residual {res:.3g})")


def _tangent(GU: np.ndarray, previous: np.ndarray) -> np.ndarray:
    """Unit tangent of the solution curve G(U) = 0, oriented like ``previous``."""
    A = np.vstack([GU, previous])
    rhs = np.zeros(A.shape[0])
    rhs[-1] = 1.0
    t = np.linalg.solve(A, rhs)
    t /= np.linalg.norm(t)
    return t if t @ previous >= 0 else -t


# ---------------------------------------------------------------------------
# orbit properties
# ---------------------------------------------------------------------------


def _floquet(sh: _Shooting, x0, M, n_states: int) -> tuple[np.ndarray, int]:
    """Multipliers (all states, largest first) and the index of the trivial one (−1 if forced)."""
    keep = sh.keep
    w, V = np.linalg.eig(M[np.ix_(keep, keep)])
    trivial_value = None
    if sh.autonomous:
        f = sh.model.rhs(sh.t0, x0, sh.current)[keep] / sh.D
        Vs = V / sh.D[:, None]
        cos = np.abs(f.conj() @ Vs) / (np.linalg.norm(f) * np.linalg.norm(Vs, axis=0))
        trivial_value = w[int(np.argmax(cos))]
    allw = np.concatenate([w, np.ones(n_states - keep.size)])
    order = np.argsort(-np.abs(allw), kind="stable")
    allw = allw[order]
    trivial = -1
    if trivial_value is not None:
        trivial = int(np.nonzero(allw == trivial_value)[0][0])
    return allw, trivial


def estimate_period(model, x0, *, t0: float = 0.0, t_max: float, rtol: float = 1e-8) -> float:
    """Period of the orbit through (or near) x0 from its returns to a section through x0.

    The section is x_j = x0_j crossed in the direction of f_j(x0), where j
    is the state that crosses fastest relative to its range over
    [t0, t0 + t_max]; the period is the first return within 5 % of the
    state's range (else the closest return).
    """
    x0 = np.asarray(x0, dtype=float)
    r = model.core.dopri5(t0, x0, t0 + t_max, rtol=rtol, atol=1e-3 * rtol, out_dt=t_max / 2000, p=model.p)
    span = r["x"].max(axis=0) - r["x"].min(axis=0)
    f = model.rhs(t0, x0)
    speed = np.where(span > 0, np.abs(f) / np.where(span > 0, span, 1.0), 0.0)
    j = int(np.argmax(speed))
    if not speed[j] > 0:
        raise ContinuationError("estimate_period: the state does not move (an equilibrium?)")
    ev = model.core.dopri5(
        t0, x0, t0 + t_max, rtol=rtol, atol=1e-3 * rtol, events=[(j, x0[j], 1 if f[j] > 0 else -1)], max_out=2,
        p=model.p,
    )
    if ev["event_t"].size == 0:
        raise ContinuationError(f"estimate_period: no return to the section within {t_max:g} s")
    scale = np.where(span > 0, span, 1.0)
    dist = np.max(np.abs(ev["event_x"] - x0) / scale, axis=1)
    close = np.nonzero(dist < 0.05)[0]
    k = int(close[0]) if close.size else int(np.argmin(dist))
    return float(ev["event_t"][k] - t0)


def _scales(amplitude: np.ndarray, keep: np.ndarray) -> np.ndarray:
    a = amplitude[keep]
    floor = 1e-3 * float(np.max(a)) if np.max(a) > 0 else 1.0
    return np.maximum(a, floor)


# ---------------------------------------------------------------------------
# public functions
# ---------------------------------------------------------------------------


def find_periodic_orbit(
    model,
    x0,
    period: float | None = None,
    *,
    forced_period: float | None = None,
    t0: float = 0.0,
    method: str = "dopri5",
    rtol: float = 1e-10,
    dt: float = 1e-4,
    tol: float = 1e-8,
    max_newton: int = 15,
    t_max: float | None = None,
    segments: int = 1,
) -> PeriodicOrbit:
    """A periodic orbit of ``model`` near x0 by single shooting at the current parameters.

    Parameters
    ----------
    model : CompiledODE
        Any compiled model.
    x0 : array_like
        A point near the orbit (e.g. the end of a simulation that settled).
    period : float, optional
        Period guess [s] of an autonomous orbit; default: from the returns
        to a section through x0 within ``t_max`` (see :func:`estimate_period`).
    forced_period : float, optional
        For a periodically forced system, the known period (e.g. 1/f_a): no
        phase condition, the period is not an unknown.
    t0 : float
        Start time of the orbit (matters for a forced system).
    method : {"dopri5", "rk4"}
        Integrator of the flow and its variational equations (see
        :class:`railsim.analysis.flow.TangentFlow`).
    rtol : float
        DOPRI5 tolerance.
    dt : float
        Largest RK4 step [s].
    tol : float
        Newton tolerance on the scaled residual (states in units of their
        amplitude on the orbit).
    max_newton : int
        Newton iterations.
    t_max : float, optional
        Search window of the period estimate (default 20 s).
    segments : int
        1: single shooting; more: multiple shooting over that many arcs of
        the period (for unstable orbits, whose growth over one period makes
        single shooting ill-conditioned).

    Returns
    -------
    PeriodicOrbit
    """
    x0 = np.asarray(x0, dtype=float)
    flow = TangentFlow(model, method=method, rtol=rtol, dt=dt)
    sh, U = _setup(flow, x0, period, None, 1.0, forced_period, t0, t_max, segments)
    pt = _newton(sh, U, tol=tol, max_iter=max_newton, fix_param=True)
    return _orbit(sh, pt, model.n_states)


def _setup(flow: TangentFlow, x0, period, param, param_scale, forced_period, t0, t_max, segments: int = 1):
    model = flow.model
    if forced_period is None:
        T = period if period is not None else estimate_period(model, x0, t0=t0, t_max=t_max or 20.0)
    else:
        T = forced_period
    if not (np.isfinite(T) and T > 0):
        raise ContinuationError(f"the period must be positive, got {T!r}")
    amp = _amplitude(flow, x0, T, t0)
    D = _scales(amp, flow.keep)
    mu = flow.model.params[param] if param is not None else np.nan
    if segments > 1:
        sh = _MultipleShooting(model, flow, x0, D, T, param, param_scale, forced_period, t0, segments=segments)
    else:
        sh = _Shooting(model, flow, x0, D, T, param, param_scale, forced_period, t0)
    sh.set_reference(x0)
    return sh, sh.pack(x0, T, mu)


def _amplitude(flow: TangentFlow, x0, T: float, t0: float, p=None) -> np.ndarray:
    """Half the peak-to-peak value of every state over one period, by the flow's own integrator."""
    X = flow.trajectory(x0, t0, t0 + T, p=p)
    return 0.5 * (X.max(axis=0) - X.min(axis=0))


def _orbit(sh: _Shooting, pt: _Point, n: int) -> PeriodicOrbit:
    x0, T, mu = sh.unpack(pt.U)
    mult, trivial = _floquet(sh, x0, pt.M, n)
    amp = _amplitude(sh.flow, x0, T, sh.t0, sh.vector(mu))
    return PeriodicOrbit(mu, T, x0, mult, trivial, len(sh.flow.neutral), amp, pt.G)


def continue_periodic_orbits(
    model,
    param: str,
    x0,
    start: float,
    stop: float,
    *,
    period: float | None = None,
    forced_period: float | None = None,
    t0: float = 0.0,
    step: float | None = None,
    max_step: float | None = None,
    min_step: float | None = None,
    max_points: int = 200,
    max_folds: int | None = None,
    method: str = "dopri5",
    rtol: float = 1e-10,
    dt: float = 1e-4,
    tol: float = 1e-8,
    max_newton: int = 8,
    t_max: float | None = None,
    refine_folds: bool = True,
    progress: bool = False,
    callback=None,
    segments: int = 1,
    amplitude_direction=None,
    bounds: tuple[float, float] | None = None,
) -> PeriodicBranch:
    """Follow a family of periodic orbits of ``model`` in parameter ``param`` from ``start`` towards ``stop``.

    Single shooting with the monodromy matrix from the variational
    equations (no finite differences of the flow), pseudo-arclength
    continuation through folds, Floquet multipliers and stability at every
    point (see the module docstring for the method and references).

    Parameters
    ----------
    model : CompiledODE
        Any compiled model, not changed (the orbits' parameter is their own).
    param : str
        The continuation parameter (model units, e.g. ``"V"`` in m/s).
    x0 : array_like
        A point near an orbit at ``param = start``.
    start, stop : float
        The family is followed from ``start`` in the direction of ``stop``
        and while the parameter stays within [min(start, stop),
        max(start, stop)]; after a fold it turns back and ends when it
        leaves that range on either side.
    period : float, optional
        Period guess at ``start`` (default: estimated from x0).
    forced_period : float, optional
        A periodically forced system: the orbit's period is fixed (no phase
        condition).
    t0 : float
        Start time of the orbits (forced systems).
    step : float, optional
        First parameter step (default: 1/40 of the range).
    max_step, min_step : float, optional
        Bounds of the arclength step, as parameter steps on a flat branch
        (defaults: 1/10 and 1e-5 of the range).  The arclength also counts
        the change of the orbit in units of its amplitudes.
    max_points : int
        Points of the branch at most.
    max_folds : int, optional
        Stop after this many folds.
    method : {"dopri5", "rk4"}
        Integrator of the flow and its variational equations (see
        :class:`railsim.analysis.flow.TangentFlow`).
    rtol : float
        DOPRI5 tolerance.
    dt : float
        Largest RK4 step [s].
    tol : float
        Newton tolerance on the scaled residual.
    max_newton : int
        Corrector iterations per point before the step is halved.
    t_max : float, optional
        Search window of the initial period estimate.
    refine_folds : bool
        Locate each fold by Brent's method on the arclength (else the
        parameter extreme of the branch points).
    progress : bool
        One line per point on stderr.
    callback : callable, optional
        Called with each new :class:`PeriodicOrbit`.
    segments : int
        Arcs of multiple shooting (1: single shooting); see :func:`find_periodic_orbit`.
    amplitude_direction : array_like, optional
        A state-space direction (e.g. the real part of the critical
        eigenvector at a Hopf point, x0 a small step along it from the
        equilibrium): the first orbit is found with its amplitude along this
        direction held and the parameter free, and the branch is followed
        towards growing amplitude.  ``start`` is then the parameter's first
        guess (e.g. the linear critical value); the branch may turn to
        either side of it.
    bounds : (float, float), optional
        The parameter range the branch is followed in (default: between
        ``start`` and ``stop``), e.g. both sides of a Hopf point.

    Returns
    -------
    PeriodicBranch
    """
    if param not in model.params:
        raise UnknownNameError(f"model {model.name!r} has no parameter {param!r}")
    span = abs(stop - start)
    if not (np.isfinite(start) and np.isfinite(stop) and span > 0):
        raise InputError(f"continue_periodic_orbits: need finite start != stop, got {start!r}, {stop!r}")
    lo, hi = (min(start, stop), max(start, stop)) if bounds is None else (min(bounds), max(bounds))
    direction = 1.0 if stop > start else -1.0
    ds = (step if step is not None else span / 40) / span
    ds_max = (max_step if max_step is not None else span / 10) / span
    ds_min = (min_step if min_step is not None else 1e-5 * span) / span
    n = model.n_states
    orbits: list[PeriodicOrbit] = []
    bifurcations: list[Bifurcation] = []
    folds: list[PeriodicOrbit] = []
    status, message = "max-points", f"{max_points} points computed"
    flow = TangentFlow(model.with_params({param: start}), method=method, rtol=rtol, dt=dt)
    sh, U = _setup(flow, np.asarray(x0, dtype=float), period, param, span, forced_period, t0, t_max, segments)
    if amplitude_direction is None:
        pt = _newton(sh, U, tol=tol, max_iter=2 * max_newton, fix_param=True)
        e_mu = np.zeros(pt.U.size)
        e_mu[-1] = direction
        tau = _tangent(pt.GU, e_mu)
    else:
        # near a Hopf point: the first orbit keeps the amplitude of x0 along the direction and finds its
        # parameter; the branch is followed towards growing amplitude
        e_a = np.zeros(U.size)
        e_a[: sh.keep.size] = np.asarray(amplitude_direction, dtype=float)[sh.keep] / sh.D
        if not np.linalg.norm(e_a) > 0:
            raise ContinuationError("the amplitude direction has no component on the non-neutral states")
        e_a /= np.linalg.norm(e_a)
        pt = _newton(sh, U, tol=tol, max_iter=2 * max_newton, fix_param=False, border=(e_a, U))
        tau = _tangent(pt.GU, e_a)
    orbits.append(_orbit(sh, pt, n))
    T0 = orbits[0].period
    D0 = sh.D.copy()  # the first scales: sizes are measured in them whatever rescaling follows
    amp0 = float(np.max(orbits[0].amplitude[sh.keep] / D0))
    sizes = [1.0]  # orbit size relative to the first
    _report(progress, callback, orbits[-1], param)
    while len(orbits) < max_points:
        sh.set_reference(orbits[-1].state)
        U_pred = pt.U + ds * tau
        try:
            new = _newton(sh, U_pred, tol=tol, max_iter=max_newton, fix_param=False, border=(tau, U_pred))
        except (ContinuationError, FlowError):
            ds *= 0.4
            if ds < ds_min:
                status, message = "step-size", f"the corrector failed down to the minimum step at {param} = "
                message += f"{orbits[-1].param:.6g}"
                break
            continue
        new_tau = _tangent(new.GU, tau)
        orbit = _orbit(sh, new, n)
        mu = orbit.param
        if mu < lo - 1e-12 * span or mu > hi + 1e-12 * span:
            status, message = "range", f"{param} left [{lo:g}, {hi:g}]"
            break
        size = float(np.max(orbit.amplitude[sh.keep] / D0)) / amp0
        turned = new_tau[-1] * tau[-1] < 0  # the parameter turned: a fold between the two points
        if size < 0.1 and (turned or size < sizes[-1]):
            # a small orbit still shrinking, or one that turned (an orbit through zero amplitude
            # comes back as the same orbit, half a period on): the branch ends at a Hopf point
            status, message = "collapsed", f"the orbit shrinks to the equilibrium (a Hopf point) near {param} = "
            message += f"{mu:.6g}"
            if not turned:
                orbits.append(orbit)
                _report(progress, callback, orbit, param)
            break
        sizes.append(size)
        if turned:
            sign = float(np.sign(tau[-1]))
            fold = _refine_fold(sh, pt, tau, ds, new, tol, max_newton, n) if refine_folds else None
            folds.append(fold or _extreme(orbits[-1], orbit, sign))
        bif = _classify(orbits[-1], orbit, len(orbits) - 1, turned)
        if bif is not None:
            if turned:
                bif.param = folds[-1].param
            bifurcations.append(bif)
        orbits.append(orbit)
        _report(progress, callback, orbit, param)
        pt, tau = new, new_tau
        grown = float(np.max(orbit.amplitude[sh.keep] / sh.D))
        if grown > 3.0 or grown < 1.0 / 3.0:
            # the orbit has grown (from a Hopf point) or shrunk threefold: scale the states by its amplitudes
            # again, so that tolerances and steps keep their meaning
            pt, tau = _rescaled(sh, pt, tau, orbit)
            ds /= max(grown, 1.0)  # the same step of the orbit in the new, larger scales
        if max_folds is not None and len(folds) >= max_folds:
            status, message = "folds", f"stopped after {len(folds)} fold(s)"
            break
        if orbit.period > 20 * T0:
            status, message = "period", f"the period grew beyond 20 times its start value near {param} = {mu:.6g}"
            break
        ds = min(ds_max, ds * (1.6 if new.iterations <= 2 else 1.2 if new.iterations <= 4 else 0.7))
    return _branch(param, model.state_names, orbits, folds, bifurcations, len(sh.flow.neutral), status, message)


def _rescaled(sh: _Shooting, pt: _Point, tau: np.ndarray, orbit: PeriodicOrbit) -> tuple[_Point, np.ndarray]:
    """The point and tangent in new state scales, the amplitudes of ``orbit`` (the point's orbit)."""
    D_old = sh.D.copy()
    sh.D = _scales(orbit.amplitude, sh.keep)
    U = sh.pack(orbit.state, orbit.period, orbit.param)
    blocks = sh.n_x // sh.keep.size
    factor = np.ones(U.size)
    factor[: sh.n_x] = np.tile(D_old / sh.D, blocks)
    t = tau * factor
    return _Point(U, pt.G, pt.GU, pt.M, pt.iterations), t / np.linalg.norm(t)


def _report(progress: bool, callback, orbit: PeriodicOrbit, param: str) -> None:
    if callback is not None:
        callback(orbit)
    if progress:
        big = float(np.max(np.abs(orbit.nontrivial_multipliers()))) if orbit.nontrivial_multipliers().size else 0.0
        value = f"{kmh(orbit.param):.3f} km/h" if param == "V" else f"{orbit.param:.6g}"  # V: the speed [m/s]
        sys.stderr.write(
            f"  {param} = {value}: T = {orbit.period:.6g} s, max |multiplier| {big:.4f} "
            f"({'stable' if orbit.stable else 'unstable'})\n"
        )
        sys.stderr.flush()


def _refine_fold(sh: _Shooting, pt: _Point, tau, ds, new: _Point, tol, max_newton, n) -> PeriodicOrbit | None:
    """The fold between pt and new: zero of the tangent's parameter component along the arclength (None if
    Brent's method fails)."""
    from scipy.optimize import brentq

    cache: dict[float, _Point] = {0.0: pt, ds: new}

    def solve(s: float) -> _Point:
        if s not in cache:
            U_pred = pt.U + s * tau
            cache[s] = _newton(sh, U_pred, tol=tol, max_iter=max_newton, fix_param=False, border=(tau, U_pred))
        return cache[s]

    def tau_mu(s: float) -> float:
        return float(_tangent(solve(s).GU, tau)[-1])

    try:
        s_star = brentq(tau_mu, 0.0, ds, xtol=1e-6 * ds, maxiter=30)
    except (ValueError, RuntimeError, ContinuationError, FlowError):
        return None
    return _orbit(sh, solve(s_star), n)


def _extreme(a: PeriodicOrbit, b: PeriodicOrbit, sign: float) -> PeriodicOrbit:
    """The orbit farther in the direction ``sign`` of the parameter."""
    return a if sign * a.param >= sign * b.param else b


def _classify(a: PeriodicOrbit, b: PeriodicOrbit, index: int, fold_here: bool) -> Bifurcation | None:
    """The bifurcation between orbits a and b, from the multipliers leaving (or entering) the unit circle."""
    ma, mb = a.nontrivial_multipliers(), b.nontrivial_multipliers()
    na, nb = int(np.sum(np.abs(ma) > 1.0)), int(np.sum(np.abs(mb) > 1.0))
    if na == nb and not fold_here:
        return None
    near = mb[int(np.argmin(np.abs(np.abs(mb) - 1.0)))] if mb.size else 1.0 + 0j
    if fold_here or (abs(near.imag) <= 1e-6 * abs(near) and near.real > 0):
        kind = "fold" if fold_here else "branch-point"
    elif abs(near.imag) <= 1e-6 * abs(near):
        kind = "period-doubling"
    else:
        kind = "torus"
    # parameter where the modulus of the crossing multiplier passes 1 (linear estimate)
    near_a = ma[int(np.argmin(np.abs(ma - near)))] if ma.size else near
    ra, rb = abs(near_a), abs(near)
    w = (1.0 - ra) / (rb - ra) if rb != ra else 0.5
    w = min(max(w, 0.0), 1.0)
    return Bifurcation(kind, float(a.param + w * (b.param - a.param)), index, complex(near))


def _branch(param, names, orbits, folds, bifurcations, n_neutral, status, message) -> PeriodicBranch:
    return PeriodicBranch(
        param_name=param,
        state_names=list(names),
        param=np.array([o.param for o in orbits]),
        period=np.array([o.period for o in orbits]),
        amplitude=np.array([o.amplitude for o in orbits]),
        multipliers=np.array([o.multipliers for o in orbits]),
        stable=np.array([o.stable for o in orbits], dtype=bool),
        states=np.array([o.state for o in orbits]),
        folds=np.array([f.param for f in folds]),
        fold_orbits=list(folds),
        bifurcations=bifurcations,
        trivial=np.array([o.trivial for o in orbits], dtype=int),
        n_neutral=n_neutral,
        status=status,
        message=message,
    )
