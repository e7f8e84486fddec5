"""Lyapunov exponents estimated from one recorded time series (the paper's "BBA" estimate, Fig. 15).

In: uniformly sampled samples of one degree of freedom (any unit) and their
times [s].
Out: :class:`SeriesLyapunov` — the ``k`` largest Lyapunov exponents [1/s]
of the dynamics reconstructed from the series, with the running estimate
along the trajectory; :func:`convergence` — the estimates for increasing
lengths of the series (the paper's Fig. 15: estimates versus series length).

Method (Eckmann & Ruelle, Rev. Mod. Phys. 57, 1985; Sano & Sawada, Phys.
Rev. Lett. 55, 1985; Eckmann, Kamphorst, Ruelle & Ciliberto, Phys. Rev. A
34, 1986; Brown, Bryant & Abarbanel, Phys. Rev. A 43, 1991 — "BBA"):

1. Delay embedding: ``y_i = (x_i, x_{i+L}, …, x_{i+(d−1)L})`` with
   dimension ``d = dim`` and lag ``L`` samples (:func:`delay_embedding`).
   The default lag is the first local minimum of the average mutual
   information between ``x_i`` and ``x_{i+L}`` (Fraser & Swinney, Phys.
   Rev. A 33, 1986 — the choice of Abarbanel's group, and it suits
   nonlinear signals, where the first zero of the autocorrelation can be
   far too long: for Lorenz's x it is at 5.2 s, the mutual-information
   minimum at 0.16 s), searched robustly against the wiggles of the
   histogram estimate; the first zero of the autocorrelation is the
   fallback when the mutual information has no minimum
   (:func:`mutual_information_lag`).
2. Reference points ``i = 0, h, 2h, …`` every ``h = horizon`` samples: one
   chain of reference points, each map carrying the one reference point to
   the next.  For each, the ``neighbours`` nearest embedded points
   (Euclidean, :class:`scipy.spatial.cKDTree`) among those more than
   ``min_separation`` samples away in time (Theiler window: points of the
   same stretch of trajectory would make the neighbourhood one-dimensional).
3. The local map over ``h`` samples is fitted by least squares on the
   displacements from the reference point, ``y_{j+h} − y_{i+h} ≈ c +
   J (y_j − y_i) [+ quadratic terms]``: ``order=1`` is the local linear
   (affine) map of Eckmann–Ruelle / Sano–Sawada, ``order=2`` the local
   quadratic polynomial of BBA, whose linear part is the Jacobian at the
   reference point, free of the curvature bias of the linear fit.  The
   displacements are scaled by the neighbourhood's RMS radius and a ridge
   term of 1e-10 (relative) keeps the normal equations regular when the
   neighbours span fewer than ``d`` directions (exactly periodic data).
4. The Jacobians are multiplied along the chain with QR re-orthonormalisation
   after every step (``J_n Q_{n−1} = Q_n R_n``); the exponents are the time
   averages of ``log |R_n,ii|`` divided by ``h·dt`` [1/s], sorted, the ``k``
   largest reported.

Defaults, chosen on Lorenz-63 (σ=10, ρ=28, β=8/3; x sampled at 0.01 s and
0.002 s, 300 time units) and a quasi-periodic forced van der Pol oscillator:

- ``horizon`` = max(1, round(L/4)) samples.  A one-sample horizon is as
  accurate for λ1 on well-resolved data but costs one QR step per sample
  (30 s for 150 000 samples) and, on heavily oversampled data, fits maps
  close to the identity; h ≈ L/4 gave λ1 within 5 % on Lorenz at both
  sample rates with 4–20 times fewer steps.
- ``neighbours`` = twice the number of fitted coefficients per component:
  2(d+1) for ``order=1`` (8 for d = 3, about Eckmann et al.'s min(2d, d+4)),
  2(1 + d + d(d+1)/2) for ``order=2`` (20 for d = 3).  More neighbours
  mean larger neighbourhoods and a larger curvature bias of the linear fit.
- ``min_separation`` = d·L samples (the time spanned by one embedded vector).

What the method can and cannot do (measured, see the tests): λ1 of Lorenz
within about 5 % from 300 time units (≈ 3 % to 10 % from 100), λ2 within
about ±0.1 1/s of 0, but λ3 only as "clearly negative" (−9 to −13 against
the true −14.57): the attractor is almost flat (dimension 2.06), so the
strongly contracting direction is hardly sampled by the neighbourhoods, a
known limitation of every time-series method.  For the same reason the
negative exponents of a periodic or quasi-periodic signal recorded on its
attractor (no transient) say how the fit treats a direction the data do not
sample, not the true contraction rate; the zero exponents are reliable.
``dim`` must unfold the attractor: a 2-torus needs d = 4 (in d = 3 the
delay-embedded torus self-intersects and λ1 comes out spuriously positive).
Exponents beyond the attractor's own number (``d`` larger than needed) are
spurious, usually very negative.

Not the library ``nolds`` (0.6.3, its ``lyap_e`` implements Eckmann et al.
1986): tried on the Lorenz series above, it cannot be imported on Python
3.11, the project's minimum (``nolds.datasets`` calls
``importlib.resources.files`` on a module, accepted from 3.12 only); run
from its source, it gave λ1 = 4.1–5.2 1/s instead of 0.906 for emb_dim 7–10,
matrix_dim 3–4, min_tsep 20 (its lag is tied to the horizon,
(emb_dim−1)/(matrix_dim−1) samples), and its brute-force O(N²) neighbour
search took 118 s for 20 000 samples (this module: about 1 s).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import lapack
from scipy.spatial import cKDTree

from railsim.errors import InputError

#: Relative ridge added to the scaled normal equations of the local fits.
RIDGE = 1e-10
#: Reference points per batch of neighbour queries and fits (bounds the memory).
_BATCH = 2048


@dataclass(frozen=True)
class SeriesLyapunov:
    """Lyapunov exponents estimated from one time series.

    Attributes
    ----------
    exponents : numpy.ndarray
        The ``k`` largest exponents [1/s], largest first.
    dim : int
        Embedding dimension (the size of the fitted Jacobians).
    lag : int
        Embedding lag [samples].
    dt : float
        Sample spacing [s].
    horizon : int
        Samples spanned by each local map (and spacing of the reference points).
    neighbours : int
        Neighbours per local fit.
    min_separation : int
        Theiler window [samples]: neighbours are farther than this in time.
    order : int
        Order of the local polynomial maps (1 linear, 2 quadratic).
    history_t : numpy.ndarray
        Series time at the end of each step of the chain [s], from the first sample.
    history : numpy.ndarray
        Running estimates after each step [1/s], shape (n_steps, k), in the
        column order of ``exponents`` (the estimate from the series up to
        ``history_t``, with neighbours from the whole series).
    all_exponents : numpy.ndarray
        All ``dim`` exponents [1/s], largest first.
    """

    exponents: np.ndarray
    dim: int
    lag: int
    dt: float
    horizon: int
    neighbours: int
    min_separation: int
    order: int
    history_t: np.ndarray
    history: np.ndarray
    all_exponents: np.ndarray

    @property
    def lag_s(self) -> float:
        """Embedding lag [s]."""
        return self.lag * self.dt

    @property
    def duration(self) -> float:
        """Length of the chain of local maps [s]."""
        return float(self.history_t[-1]) if self.history_t.size else 0.0


def delay_embedding(signal: np.ndarray, dim: int, lag: int) -> np.ndarray:
    """Delay-coordinate vectors of a scalar series.

    Parameters
    ----------
    signal : numpy.ndarray
        Samples x_0 … x_{n−1} (any unit).
    dim : int
        Embedding dimension d ≥ 1.
    lag : int
        Delay L ≥ 1 [samples].

    Returns
    -------
    numpy.ndarray
        Shape (n − (d−1)L, d); row i is ``(x_i, x_{i+L}, …, x_{i+(d−1)L})``.
    """
    x = np.asarray(signal, dtype=float).ravel()
    dim, lag = int(dim), int(lag)
    if dim < 1 or lag < 1:
        raise InputError("delay_embedding: dim and lag must be >= 1")
    n = x.size - (dim - 1) * lag
    if n < 1:
        raise InputError(f"delay_embedding: {x.size} samples are too few for dim={dim}, lag={lag}")
    return np.lib.stride_tricks.sliding_window_view(x, (dim - 1) * lag + 1)[:, ::lag].copy()


def mutual_information_lag(signal: np.ndarray, *, max_lag: int | None = None, bins: int | None = None) -> int:
    """Embedding lag: the first local minimum of the average mutual information.

    The mutual information I(L) between x_i and x_{i+L} is estimated with a
    two-dimensional histogram of equal-width bins (Fraser & Swinney 1986).
    The lag is the first L at which I falls (I(L) < I(L−1)) to its lowest
    value over lags L/2 … 3L/2, searched from the lag where the
    autocorrelation first falls below 0.9: the histogram estimate wiggles
    (bin quantisation), most at short lags and for periodic signals, and a
    plain first local minimum was at 2 samples for a van der Pol cycle and
    a sine sampled 100–130 times a period, instead of about a quarter period.
    Without such a minimum up to ``max_lag``, the first zero crossing of
    the autocorrelation is returned instead.

    Parameters
    ----------
    signal : numpy.ndarray
        Uniformly sampled samples (any unit).
    max_lag : int, optional
        Largest lag tried [samples]; default a tenth of the series.
    bins : int, optional
        Histogram bins per axis; default sqrt(n/20) within [8, 32].

    Returns
    -------
    int
        The lag [samples].

    Raises
    ------
    ValueError
        For a constant series, or when neither criterion finds a lag.
    """
    x = np.asarray(signal, dtype=float).ravel()
    n = x.size
    lo, hi = float(x.min()), float(x.max())
    if not hi > lo:
        raise InputError("mutual_information_lag: the signal is constant")
    max_lag = int(max_lag) if max_lag is not None else max(3, n // 10)
    max_lag = min(max_lag, n - 2)
    bins = int(bins) if bins is not None else int(np.clip(round(np.sqrt(n / 20.0)), 8, 32))
    idx = np.minimum(((x - lo) / (hi - lo) * bins).astype(np.int64), bins - 1)

    def mi(lag: int) -> float:
        a, b = idx[:-lag], idx[lag:]
        pab = np.bincount(a * bins + b, minlength=bins * bins).astype(float) / a.size
        pa = np.bincount(a, minlength=bins).astype(float) / a.size
        pb = np.bincount(b, minlength=bins).astype(float) / a.size
        outer = np.outer(pa, pb).ravel()
        nz = pab > 0
        return float(np.sum(pab[nz] * np.log(pab[nz] / outer[nz])))

    y = x - x.mean()
    m = int(2 ** np.ceil(np.log2(2 * n)))
    f = np.fft.rfft(y, m)
    acf = np.fft.irfft(f * np.conj(f), m)[: max_lag + 1]
    acf = acf / acf[0]
    # I(L) for L = 1 … computed as needed.  The search starts where the autocorrelation has fallen
    # below 0.9: before, the joint histogram is a thin band along its diagonal and the estimate's
    # wiggles are bin quantisation.  A minimum counts when it is the lowest over [L/2, 3L/2].
    start = max(2, int(np.argmax(acf < 0.9))) if np.any(acf < 0.9) else max_lag + 1
    curve = [np.inf]
    for lag in range(start, max_lag + 1):
        top = min(max_lag, lag + lag // 2)
        while len(curve) <= top:
            curve.append(mi(len(curve)))
        window = curve[(lag + 1) // 2 : top + 1]
        if curve[lag] < curve[lag - 1] and curve[lag] <= min(window):
            return lag
    # fallback: first zero crossing of the autocorrelation
    below = np.nonzero(acf <= 0.0)[0]
    if below.size:
        return int(max(1, below[0]))
    raise InputError(
        f"mutual_information_lag: no minimum of the mutual information and no zero of the autocorrelation "
        f"up to {max_lag} samples; give the lag"
    )


def _uniform_dt(t: np.ndarray, n: int) -> float:
    t = np.asarray(t, dtype=float).ravel()
    if t.size != n:
        raise InputError(f"t has {t.size} samples, signal {n}")
    if n < 2:
        raise InputError("need at least two samples")
    dt = (t[-1] - t[0]) / (n - 1)
    if not dt > 0 or np.max(np.abs(np.diff(t) - dt)) > 1e-6 * dt + 1e-12 * abs(t[-1]):
        raise InputError("the samples must be uniformly spaced in time, increasing")
    return float(dt)


def _design(u: np.ndarray, order: int) -> np.ndarray:
    """Rows (1, u, [u_a u_b for a <= b]) for displacements u of shape (R, K, d)."""
    cols = [np.ones(u.shape[:2] + (1,)), u]
    if order == 2:
        ia, ib = np.triu_indices(u.shape[-1])
        cols.append(u[..., ia] * u[..., ib])
    return np.concatenate(cols, axis=-1)


def _jacobians(
    emb: np.ndarray, refs: np.ndarray, n_search: int, horizon: int, neighbours: int, separation: int, order: int
) -> np.ndarray:
    """Local Jacobians (R, d, d) at the reference points, each over ``horizon`` samples."""
    d = emb.shape[1]
    tree = cKDTree(emb[:n_search])
    # the Theiler window holds at most 2w + 1 points, so this many candidates always suffice
    n_query = min(n_search, neighbours + 2 * separation + 1)
    out = np.empty((refs.size, d, d))
    for start in range(0, refs.size, _BATCH):
        r = refs[start : start + _BATCH]
        _, cand = tree.query(emb[r], k=n_query)
        cand = cand.reshape(r.size, n_query)
        valid = np.abs(cand - r[:, None]) > separation
        if np.any(valid.sum(axis=1) < neighbours):
            raise InputError(
                f"too few neighbours outside the Theiler window ({separation} samples): use a longer series, "
                f"fewer neighbours or a smaller min_separation"
            )
        pick = np.argsort(~valid, axis=1, kind="stable")[:, :neighbours]
        nb = np.take_along_axis(cand, pick, axis=1)
        dy = emb[nb] - emb[r][:, None, :]
        dz = emb[nb + horizon] - emb[r + horizon][:, None, :]
        scale = np.sqrt(np.mean(np.sum(dy * dy, axis=-1), axis=-1))
        scale = np.where(scale > 0, scale, 1.0)[:, None, None]
        X = _design(dy / scale, order)
        A = np.einsum("rkp,rkq->rpq", X, X)
        p = A.shape[-1]
        A += (RIDGE * np.trace(A, axis1=1, axis2=2) / p)[:, None, None] * np.eye(p)
        B = np.einsum("rkp,rkd->rpd", X, dz)
        C = np.linalg.solve(A, B)  # (R, p, d): row 1 + a holds ∂z/∂u_a
        out[start : start + r.size] = np.transpose(C[:, 1 : 1 + d, :], (0, 2, 1)) / scale
    return out


def _qr_chain(jac: np.ndarray) -> np.ndarray:
    """log |R_ii| of the QR re-orthonormalised product of the Jacobians, shape (n, d)."""
    n, d, _ = jac.shape
    logs = np.empty((n, d))
    q = np.eye(d)
    tiny = np.finfo(float).tiny
    for i in range(n):
        qr, tau, _, _ = lapack.dgeqrf(jac[i] @ q)
        logs[i] = np.log(np.maximum(np.abs(np.diag(qr)), tiny))
        q, _, _ = lapack.dorgqr(qr, tau)
    return logs


def lyapunov_from_series(
    t: np.ndarray,
    signal: np.ndarray,
    *,
    dim: int,
    lag: int | None = None,
    k: int = 3,
    neighbours: int | None = None,
    horizon: int | None = None,
    min_separation: int | None = None,
    order: int = 1,
) -> SeriesLyapunov:
    """The ``k`` largest Lyapunov exponents from one uniformly sampled series.

    Eckmann–Ruelle / Sano–Sawada local linear maps (``order=1``) or BBA
    local quadratic maps (``order=2``) fitted on neighbourhoods of the
    delay-embedded series, multiplied along the trajectory with QR
    re-orthonormalisation; see the module docstring for the method, the
    defaults and what the estimate is good for.

    Parameters
    ----------
    t : numpy.ndarray
        Sample times [s], uniformly spaced.
    signal : numpy.ndarray
        Samples of one degree of freedom (any unit; the exponents do not depend on it).
    dim : int
        Embedding dimension d (the size of the Jacobians), ≥ k.
    lag : int, optional
        Embedding lag [samples]; default :func:`mutual_information_lag`.
    k : int
        Number of exponents reported (the largest).
    neighbours : int, optional
        Neighbours per local fit; default twice the fitted coefficients per
        component, 2(d+1) for order 1, 2(1+d+d(d+1)/2) for order 2.
    horizon : int, optional
        Samples spanned by each local map, and the spacing of the reference
        points [samples]; default max(1, round(lag/4)).
    min_separation : int, optional
        Theiler window [samples]: neighbours must be more than this far in
        time from the reference point; default ``dim * lag``.
    order : {1, 2}
        Order of the local polynomial maps.

    Returns
    -------
    SeriesLyapunov
        The exponents [1/s], largest first, with the settings used and the running estimate.

    Raises
    ------
    ValueError
        For bad settings or a series too short for them.
    """
    x = np.asarray(signal, dtype=float).ravel()
    if not np.all(np.isfinite(x)):
        raise InputError("the signal has non-finite samples")
    dt = _uniform_dt(t, x.size)
    dim, k, order = int(dim), int(k), int(order)
    if order not in (1, 2):
        raise InputError("order must be 1 (linear maps) or 2 (quadratic maps)")
    if not 1 <= k <= dim:
        raise InputError(f"k must lie in 1..dim, got k={k}, dim={dim}")
    lag = mutual_information_lag(x) if lag is None else int(lag)
    if lag < 1:
        raise InputError("lag must be >= 1 sample")
    horizon = max(1, round(lag / 4)) if horizon is None else int(horizon)
    if horizon < 1:
        raise InputError("horizon must be >= 1 sample")
    n_coef = 1 + dim + (dim * (dim + 1) // 2 if order == 2 else 0)
    neighbours = 2 * n_coef if neighbours is None else int(neighbours)
    if neighbours < n_coef:
        raise InputError(f"need at least {n_coef} neighbours for order {order} maps in {dim} dimensions")
    separation = dim * lag if min_separation is None else int(min_separation)
    if separation < 0:
        raise InputError("min_separation must be >= 0")

    emb = delay_embedding(x, dim, lag)
    n_search = emb.shape[0] - horizon  # candidates must have an image h samples on
    refs = np.arange(0, n_search, horizon)
    if refs.size < 2 or n_search < neighbours + 2 * separation + 1:
        raise InputError(
            f"{x.size} samples are too few for dim={dim}, lag={lag}, horizon={horizon}, "
            f"neighbours={neighbours}, min_separation={separation}"
        )
    jac = _jacobians(emb, refs, n_search, horizon, neighbours, separation, order)
    logs = _qr_chain(jac) / (horizon * dt)
    steps = np.arange(1, refs.size + 1)
    running = np.cumsum(logs, axis=0) / steps[:, None]
    perm = np.argsort(running[-1])[::-1]
    all_exp = running[-1, perm]
    return SeriesLyapunov(
        exponents=all_exp[:k].copy(),
        dim=dim,
        lag=lag,
        dt=dt,
        horizon=horizon,
        neighbours=neighbours,
        min_separation=separation,
        order=order,
        history_t=(refs + horizon) * dt,
        history=running[:, perm[:k]],
        all_exponents=all_exp,
    )


def convergence(t: np.ndarray, signal: np.ndarray, lengths, **kw) -> tuple[np.ndarray, np.ndarray]:
    """Estimates for increasing lengths of the series (the paper's Fig. 15).

    Each estimate is a separate :func:`lyapunov_from_series` on the first
    ``length`` seconds of the series, i.e. its first round(length/dt)
    samples (neighbours from that part only).  The
    lag, when not given, is chosen once from the whole series so that all
    lengths use the same embedding.

    Parameters
    ----------
    t : numpy.ndarray
        Sample times [s], uniformly spaced.
    signal : numpy.ndarray
        Samples of one degree of freedom.
    lengths : sequence of float
        Series lengths [s], each at most the length of the series.
    **kw
        Passed to :func:`lyapunov_from_series` (``dim`` is required).

    Returns
    -------
    lengths : numpy.ndarray
        The lengths used [s]: samples used × dt, shape (n,).
    estimates : numpy.ndarray
        Exponents [1/s], largest first, shape (n, k).
    """
    x = np.asarray(signal, dtype=float).ravel()
    t = np.asarray(t, dtype=float).ravel()
    dt = _uniform_dt(t, x.size)
    lengths = np.atleast_1d(np.asarray(lengths, dtype=float))
    total = x.size * dt  # n samples span a length of n·dt
    if lengths.size == 0 or np.any(lengths <= 0) or np.any(lengths > total + 0.5 * dt):
        raise InputError(f"lengths must lie in (0, {total:g}] s")
    if kw.get("lag") is None:
        kw["lag"] = mutual_information_lag(x)
    used, rows = [], []
    for length in lengths:
        n = min(x.size, int(round(length / dt)))
        est = lyapunov_from_series(t[:n], x[:n], **kw)
        used.append(n * dt)
        rows.append(est.exponents)
    return np.asarray(used), np.vstack(rows)
