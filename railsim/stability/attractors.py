"""What a trajectory settles on: equilibrium, cycle, torus, chaos, flange contact, divergence or wheel lift.

In: one member of an ensemble run (:class:`railsim.running.ensemble.EnsembleResult`):
its status, its Poincaré samples (the state at each crossing of the section,
with the half range of every watched state over the cycle that ended there)
and the range of the watched states over the record.
Out: :class:`Attractor` — the kind (one of :data:`ATTRACTOR_KINDS`, or
``undecided`` while the record cannot tell), the size, amplitudes and
frequency of the motion and the figures the verdict rests on.

The verdict rests on the whole settled record, never on one window: on the
sequence of cycle sizes A_k (the largest half range of the ``size``
states, the wheelsets' lateral displacements for a vehicle, over cycle k)
and on the section points P_k (the watched states at the crossings, each
scaled by its half range over the record).  The first cycle of a record is
a part cycle and is left out.  Criteria, in order:

1. Status: a non-finite state, a guarded state past its limit (a wheelset
   past the flange: off the contact table) or a failed step is
   ``diverged``; a wheel load below the lift threshold is ``wheel-lift``.
2. Too few returns (fewer than :data:`MIN_RETURNS` cycles): a record size
   below ``hunting_size`` is ``equilibrium``; otherwise ``undecided`` (the
   caller re-centres the section at the motion's middle and looks longer);
   at the end of the look, a motion without regular returns is ``chaotic``.
3. A_k at the end of the record below ``equilibrium_size``: ``equilibrium``.
4. Decay or growth, within the record and from record to record.  Within
   the record: the straight line through A_k against time; its change over
   the record relative to the mean size is *significant* when it exceeds
   ``trend_tol`` and three standard errors of the slope (so the fluctuating
   sizes of a chaotic or modulated motion are no trend).  From record to
   record: the mean of A_k over this record against the last one's
   (``history``), a drop or rise beyond ``drop_tol`` and beyond three
   standard errors of the two means (so that a chaotic motion's
   fluctuating size is no decay either).  A decaying
   motion is the equilibrium once its size is below ``hunting_size`` or
   below ``collapse`` (30 %) of the motion it came from (``reference``),
   or when its decay accelerates from record to record (three records, each
   drop beyond ``drop_tol`` and larger than the one before: the passage past
   a cycle that has vanished in a fold; a convergence to a smaller cycle
   slows down instead); until then it is ``undecided`` (it may yet settle on
   a smaller motion),
   and at the end of the look a motion still decaying is the equilibrium.
   A growing one is ``undecided`` until the end of the look.  A steady
   motion needs two records (one when its size is at least
   ``near_reference`` of ``reference``: the attractor it came from goes on).
5. A motion of steady size is classified by its section points: ``periodic``
   (multiplicity p, a period-p orbit) when P_{k+p} repeats P_k within
   ``periodic_tol`` for some p <= :data:`MAX_MULTIPLICITY` over the second
   half of the record; otherwise by how nearest neighbours among the section
   points separate after one return, the median of log(|P_{k+1} − P_{j+1}| /
   |P_k − P_j|) over every point k and its nearest neighbour j (a sampled
   Lyapunov exponent per return): on a torus the return map is a rotation
   of a closed curve and neighbours stay neighbours (median below
   :data:`TORUS_DIVERGENCE`), ``quasi-periodic``; on a chaotic attractor they
   separate (above :data:`CHAOS_DIVERGENCE`), ``chaotic``.  Between the two
   the samples are ambiguous: the caller decides with the largest Lyapunov
   exponent from the variational equations (:func:`resolve_with_lyapunov`).
6. A motion whose wheelsets reach the flange contact (``flange_clearance``,
   the lateral displacement where the contact angle jumps onto the flange)
   is ``flange-bounded``; ``motion`` keeps its kind from step 5.

Hunting attractors are the bounded self-excited motions: ``periodic``,
``quasi-periodic``, ``chaotic`` and ``flange-bounded`` (see :attr:`Attractor.hunting`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from railsim.errors import InputError

#: The kinds of attractor a trajectory is classified as.
ATTRACTOR_KINDS = ("equilibrium", "periodic", "quasi-periodic", "chaotic", "flange-bounded", "diverged", "wheel-lift")
#: The kinds that are hunting: bounded self-excited motions.
HUNTING_KINDS = ("periodic", "quasi-periodic", "chaotic", "flange-bounded")
#: Fewest whole cycles in a record for a verdict from its returns.
MIN_RETURNS = 6
#: Largest multiplicity p of a period-p orbit looked for.
MAX_MULTIPLICITY = 8
#: Median log neighbour separation per return below which the motion is a torus.
TORUS_DIVERGENCE = 0.15
#: ... and above which it is chaotic.
CHAOS_DIVERGENCE = 0.45

_STATUS_KIND = {
    "diverged": "diverged",
    "flange": "diverged",
    "max-steps": "diverged",
    "step-size": "diverged",
    "wheel-lift": "wheel-lift",
}
_STATUS_NOTE = {
    "diverged": "the state became non-finite or left the model's range",
    "flange": "a wheelset passed the flange limit (off the contact table: derailment in the model's terms)",
    "max-steps": "the integrator reached its step limit",
    "step-size": "the integrator's step size collapsed",
    "wheel-lift": "a vertical wheel load fell below the lift threshold",
}


@dataclass
class Attractor:
    """The verdict on one trajectory.

    Attributes
    ----------
    kind : str
        One of :data:`ATTRACTOR_KINDS`, or ``undecided``.
    size : float
        Largest half range of the size states over the last quarter of the
        record's cycles (the record's when there are no cycles) [state units, m for a vehicle].
    amplitudes : dict of str to float
        Half range of each watched state over the second half of the record's cycles.
    frequency : float
        Returns to the section per second [Hz] (NaN without returns).
    cycles : int
        Whole cycles in the record.
    level, level_se : float
        The mean cycle size over the record (the record's size without
        cycles) and its standard error (from the scatter of the sizes, a
        quarter of the cycles counted as independent).
    trend : float
        Change of the cycle size over the record relative to its mean (significant or not).
    multiplicity : int
        p of a period-p orbit (0 when not periodic).
    repeat : float
        Smallest scaled distance between P_{k+p} and P_k (p = 1..8) over the second half.
    divergence : float
        Median log neighbour separation per return (NaN when not computed).
    lyapunov : float or None
        Largest Lyapunov exponent [1/s] when the samples were ambiguous and it was computed.
    motion : str
        For ``flange-bounded``: the kind of the motion (periodic, ...); otherwise ``kind``.
    note : str
        What decided, in words.
    """

    kind: str
    size: float = 0.0
    amplitudes: dict[str, float] = field(default_factory=dict)
    frequency: float = float("nan")
    cycles: int = 0
    level: float = 0.0
    level_se: float = 0.0
    trend: float = 0.0
    multiplicity: int = 0
    repeat: float = float("nan")
    divergence: float = float("nan")
    lyapunov: float | None = None
    motion: str = ""
    note: str = ""
    hunting_size: float = field(default=0.0, repr=False)

    @property
    def hunting(self) -> bool:
        """A bounded self-excited motion of at least the hunting size."""
        return self.kind in HUNTING_KINDS and self.size >= self.hunting_size

    @property
    def decided(self) -> bool:
        return self.kind != "undecided"

    @property
    def ambiguous(self) -> bool:
        """Neither periodic nor clearly a torus or chaos from the samples (see :func:`resolve_with_lyapunov`)."""
        d = self.divergence
        return self.motion in ("quasi-periodic", "chaotic") and TORUS_DIVERGENCE <= d <= CHAOS_DIVERGENCE

    def as_dict(self) -> dict:
        """The verdict as JSON-ready values (SI units)."""
        return {
            "kind": self.kind,
            "motion": self.motion,
            "size": self.size,
            "frequency_hz": self.frequency,
            "cycles": self.cycles,
            "trend": self.trend,
            "multiplicity": self.multiplicity,
            "repeat": self.repeat,
            "divergence": self.divergence,
            "lyapunov_per_s": self.lyapunov,
            "note": self.note,
        }


def classify(
    result,
    member: int,
    *,
    size_states: tuple[str, ...] | None = None,
    equilibrium_size: float = 1e-5,
    hunting_size: float = 5e-5,
    trend_tol: float = 0.03,
    periodic_tol: float = 5e-3,
    flange_clearance: float | None = None,
    reference: float | None = None,
    collapse: float = 0.3,
    history: tuple[tuple[float, float], ...] = (),
    drop_tol: float = 0.02,
    near_reference: float = 0.9,
    final: bool = False,
) -> Attractor:
    """Classify member ``member`` of an ensemble run (criteria in the module docstring).

    Parameters
    ----------
    result : EnsembleResult
        The run (RK4: the cycle ranges are needed).
    member : int
        Which member.
    size_states : tuple of str, optional
        Watched states whose half range is the motion's size (default: all watched).
    equilibrium_size : float
        A size below this is the equilibrium [state units].
    hunting_size : float
        Smallest size of a hunting motion [state units].
    trend_tol : float
        Smallest relative change of the size over the record that counts as a trend.
    periodic_tol : float
        Scaled distance within which section points repeat (periodic).
    flange_clearance : float, optional
        Lateral displacement of flange contact [m]; a motion of the size
        states reaching it is ``flange-bounded``.
    reference : float, optional
        Size of the attractor the trajectory started on (at the previous
        speed of a path) [state units].
    collapse : float
        A decay is the equilibrium once the size is below ``collapse`` ×
        ``reference`` (the motion has left the attractor it came from).
    history : tuple of (float, float)
        The ``level`` and ``level_se`` of the trajectory's earlier records at
        these parameters, oldest first [state units].
    drop_tol : float
        A record whose level is this fraction below (above) the last
        record's, and three combined standard errors, has decayed (grown).
    near_reference : float
        One steady record is enough when the size is at least this fraction of ``reference``.
    final : bool
        The last look: no ``undecided`` verdicts (see the module docstring).
    """
    watch = list(result.watch)
    size_states = tuple(watch) if size_states is None else tuple(size_states)
    cols = [watch.index(s) for s in size_states]
    status = result.status[member]

    def verdict(kind: str, note: str, **kw) -> Attractor:
        return Attractor(kind, motion=kw.pop("motion", kind), note=note, hunting_size=hunting_size, **kw)

    if status in _STATUS_KIND:
        return verdict(_STATUS_KIND[status], _STATUS_NOTE[status])
    if status not in ("ok",):
        raise InputError(f"member {member}: cannot classify a run with status {status!r}")
    rng = result.section_range[member][1:]
    times = result.section_t[member]
    record = 0.5 * (result.record_max[member] - result.record_min[member])
    record_size = float(np.max(record[cols])) if cols else 0.0
    K = rng.shape[0]
    amplitudes = {n: float(record[j]) for j, n in enumerate(watch)}
    frequency = float((times.size - 1) / (times[-1] - times[0])) if times.size >= 2 else float("nan")
    if K < MIN_RETURNS:
        few = {"size": record_size, "amplitudes": amplitudes, "frequency": frequency, "cycles": K,
               "level": record_size}
        if record_size < hunting_size:
            return verdict("equilibrium", f"{K} cycles in the record, size {record_size:.3g} below the hunting size",
                           **few)
        if not final:
            return verdict("undecided", f"only {K} returns to the section", **few)
        return verdict("chaotic", f"no regular returns to the section ({K} in the record)", **few)
    A = np.max(rng[:, cols], axis=1) if cols else np.zeros(K)
    q = max(1, K // 4)
    size = float(np.max(A[-q:]))
    half = rng[K // 2 :]
    amplitudes = {n: float(np.max(half[:, j])) for j, n in enumerate(watch)}
    base = {"size": size, "amplitudes": amplitudes, "frequency": frequency, "cycles": K}
    if size < equilibrium_size:
        return verdict("equilibrium", f"the cycles decayed to {size:.3g}", **base)
    level = float(np.mean(A))  # what record is compared with record: the mean size and its standard error
    level_se = float(np.std(A) / np.sqrt(max(1.0, K / 4.0)))
    levels = [*history, (level, level_se)]
    base.update(level=level, level_se=level_se)
    trend, significant = _trend(times[1:], A, trend_tol)
    base["trend"] = trend
    falling = significant and trend < 0 and not _decay_slows(A)
    dropped = len(levels) >= 2 and _changed(levels[-2], levels[-1], drop_tol) < 0
    grew = (len(levels) >= 2 and _changed(levels[-2], levels[-1], drop_tol) > 0) or (significant and trend > 0)
    decaying = falling or dropped or (significant and trend < 0)
    how = f"{100 * trend:+.1f} % over the record" + (
        f", {100 * (levels[-1][0] / levels[-2][0] - 1):+.1f} % from the last record" if len(levels) >= 2 else ""
    )
    if decaying and size < hunting_size and (falling or dropped):
        return verdict("equilibrium", f"the cycles decay ({how}) below the hunting size", **base)
    if decaying and reference is not None and size < collapse * reference and (falling or dropped):
        return verdict(
            "equilibrium", f"the cycles decay ({how}) below {100 * collapse:.0f} % of the motion they came from", **base
        )
    if decaying and _accelerating(levels, drop_tol):
        return verdict("equilibrium", f"the decay accelerates ({how}): the motion passes a vanished cycle", **base)
    if decaying:
        if final:
            return verdict("equilibrium", f"the cycles still decay at the end of the look ({how})", **base)
        return verdict("undecided", f"the cycles decay ({how})", **base)
    if grew and not final:
        return verdict("undecided", f"the cycles grow ({how})", **base)
    near = reference is not None and size >= near_reference * reference
    if len(levels) < 2 and not near and not final:
        return verdict("undecided", "one steady record: looking at one more", **base)
    # steady (or the end of the look): what the section points say
    P = _scaled_points(result, member, watch)
    multiplicity, repeat = _repetition(P, periodic_tol)
    base["repeat"] = repeat
    if multiplicity:
        motion = "periodic"
        note = f"the section points repeat after {multiplicity} return(s) within {repeat:.2g}"
        divergence = float("nan")
    else:
        divergence = _neighbour_divergence(P)
        motion = "chaotic" if divergence > 0.5 * (TORUS_DIVERGENCE + CHAOS_DIVERGENCE) else "quasi-periodic"
        note = f"the section points do not repeat ({repeat:.2g}); neighbours separate by {divergence:.2f} per return"
    base.update(multiplicity=multiplicity, divergence=divergence)
    if flange_clearance is not None and cols:
        reach = float(np.max(np.maximum(np.abs(result.record_max[member][cols]),
                                        np.abs(result.record_min[member][cols]))))
        if reach >= flange_clearance:
            return verdict("flange-bounded", note + f"; the wheelsets reach the flange ({1e3 * reach:.2f} mm)",
                           motion=motion, **base)
    return verdict(motion, note, **base)


def _trend(t: np.ndarray, A: np.ndarray, tol: float) -> tuple[float, bool]:
    """Relative change of A over the record from a least-squares line, and whether it is significant
    (above ``tol`` and three standard errors of the slope)."""
    K = A.size
    u = (t - t[0]) / max(t[-1] - t[0], 1e-300) if t.size == K and K > 1 else np.linspace(0.0, 1.0, K)
    mean = float(np.mean(A))
    if K < 3 or not mean > 0:
        return 0.0, False
    uc = u - u.mean()
    sxx = float(uc @ uc)
    if not sxx > 0:
        return 0.0, False
    b = float(uc @ (A - mean)) / sxx
    resid = A - mean - b * uc
    se = float(np.sqrt(max(resid @ resid, 0.0) / (K - 2) / sxx))
    change = b * (u[-1] - u[0]) / mean
    return change, abs(change) > tol and abs(b) > 3.0 * se


def _changed(old: tuple[float, float], new: tuple[float, float], tol: float) -> int:
    """-1 / +1 when the level ``new`` = (mean, se) is significantly below / above ``old``, else 0."""
    (a, sa), (b, sb) = old, new
    if abs(b - a) <= tol * a or abs(b - a) <= 3.0 * float(np.hypot(sa, sb)):
        return 0
    return -1 if b < a else 1


def _accelerating(levels: list[tuple[float, float]], tol: float) -> bool:
    """Whether the levels of the last three records fall significantly each time, the second drop larger than
    the first (a passage past a vanished cycle: a convergence to a smaller one slows down)."""
    if len(levels) < 3:
        return False
    a, b, c = levels[-3:]
    if _changed(a, b, tol) >= 0 or _changed(b, c, tol) >= 0:
        return False
    return bool(b[0] - c[0] > a[0] - b[0])


def _decay_slows(A: np.ndarray) -> bool:
    """Whether the logarithmic decrement of the second half of A is below half that of the first."""
    K = A.size
    h = K // 2
    a0, a1, a2 = np.mean(A[: max(1, K // 6)]), np.mean(A[h - max(1, K // 12) : h + max(1, K // 12)]), np.mean(
        A[-max(1, K // 6) :]
    )
    if min(a0, a1, a2) <= 0:
        return False
    first, second = np.log(a0 / a1), np.log(a1 / a2)
    return bool(second < 0.5 * first)


def _scaled_points(result, member: int, watch: list[str]) -> np.ndarray:
    """The section points in the watched states, each scaled by its half range over the record."""
    X = result.section_x[member][1:]
    # the watched states' columns of the full state: the caller's watch order
    cols = [result.state_names.index(n) for n in watch]
    half = 0.5 * (result.record_max[member] - result.record_min[member])
    scale = np.maximum(half, 1e-3 * max(float(np.max(half)), 1e-300))
    return X[:, cols] / scale


def _repetition(P: np.ndarray, tol: float) -> tuple[int, float]:
    """(p, distance): the smallest p whose points repeat within ``tol`` over the second half, else (0, best)."""
    K = P.shape[0]
    best = float("inf")
    for p in range(1, MAX_MULTIPLICITY + 1):
        start = K // 2
        if K - start - p < 2:
            break
        d = float(np.max(np.max(np.abs(P[start + p :] - P[start : K - p]), axis=1)))
        best = min(best, d)
        if d <= tol:
            return p, d
    return 0, best


def _neighbour_divergence(P: np.ndarray) -> float:
    """Median log of the separation of nearest neighbours among the section points after one return."""
    K = P.shape[0]
    if K < 4:
        return float("nan")
    Q = P[:-1]
    D = np.linalg.norm(Q[:, None, :] - Q[None, :, :], axis=2)
    np.fill_diagonal(D, np.inf)
    for k in range(K - 1):  # a neighbour that is the next or previous point says nothing
        for j in (k - 1, k + 1):
            if 0 <= j < K - 1:
                D[k, j] = np.inf
    j = np.argmin(D, axis=1)
    d0 = D[np.arange(K - 1), j]
    d1 = np.linalg.norm(P[1:] - P[j + 1], axis=1)
    ok = np.isfinite(d0) & (d0 > 0) & (d1 > 0)
    if not np.any(ok):
        return float("nan")
    return float(np.median(np.log(d1[ok] / d0[ok])))


def resolve_with_lyapunov(attractor: Attractor, exponent: float, period: float, averaged: float) -> Attractor:
    """Settle a quasi-periodic/chaotic verdict with the largest Lyapunov exponent ``exponent`` [1/s].

    Chaotic when the exponent exceeds both 0.02 per cycle of the motion
    (``period`` [s]) and 4 / ``averaged`` (``averaged``: the time it was
    averaged over [s]): the largest exponent of a torus is zero, and its
    finite-time estimate decays like the logarithm of the tangent vector's
    initial transient growth over the averaging time.
    """
    from dataclasses import replace

    threshold = max(0.02 / period, 4.0 / averaged)
    chaotic = exponent > threshold
    motion = "chaotic" if chaotic else "quasi-periodic"
    kind = attractor.kind if attractor.kind == "flange-bounded" else motion
    note = attractor.note + (
        f"; largest Lyapunov exponent {exponent:.3g} 1/s over {averaged:.0f} s "
        f"({'above' if chaotic else 'below'} {threshold:.3g} 1/s: {motion})"
    )
    return replace(attractor, kind=kind, motion=motion, note=note, lyapunov=float(exponent))


def attractor_of(
    model,
    x0,
    *,
    section: str,
    record: float,
    settle: float = 0.0,
    looks: int = 6,
    watch: tuple[str, ...] | None = None,
    size_states: tuple[str, ...] | None = None,
    section_value: float = 0.0,
    section_direction: int = -1,
    params=None,
    dt: float = 1e-3,
    diverge_limit: float | None = 1e6,
    lyapunov: bool = False,
    **options,
) -> Attractor:
    """What the trajectory of any compiled model from ``x0`` settles on.

    The trajectory is simulated for ``settle`` seconds, then in records of
    ``record`` seconds, each classified by :func:`classify` with the earlier
    ones as its history, until one is decided or ``looks`` records have been
    taken (the last final).  With ``lyapunov`` a motion that is neither
    periodic nor a decay gets the largest Lyapunov exponent over one record
    (:func:`resolve_with_lyapunov`).

    Parameters
    ----------
    model : CompiledODE
    x0 : array_like
        Start state.
    section : str
        State of the Poincaré section (crossings of ``section_value`` in
        ``section_direction``).
    record, settle : float
        [s].
    looks : int
        Records at most.
    watch : tuple of str, optional
        Watched states (default: every state).
    size_states : tuple of str, optional
        The states whose half range is the size (default: ``watch``).
    params : mapping, optional
        Parameter overrides (the model is not changed).
    dt : float
        RK4 step [s].
    diverge_limit : float or None
        |state| of the size states beyond which the run has diverged.
    **options
        Passed to :func:`classify` (``equilibrium_size``, ``hunting_size``, ...).
    """
    from railsim.running.ensemble import Watch, integrate_ensemble

    watch = tuple(model.state_names) if watch is None else tuple(watch)
    size_states = watch if size_states is None else tuple(size_states)
    w = Watch(watch=watch, guard=size_states, diverge_limit=diverge_limit, section=section,
              section_direction=section_direction)
    P = None if params is None else [dict(params)]
    x = np.asarray(x0, dtype=float)[None]
    history: list[float] = []
    for k in range(looks):
        start = settle if k == 0 else 0.0
        r = integrate_ensemble(model, x, t_end=start + record, params=P, dt=dt, watch=w, record_from=start,
                               section_values=[section_value], threads=1)
        a = classify(r, 0, size_states=size_states, history=tuple(history), final=k == looks - 1, **options)
        history.append((a.level, a.level_se))
        x = r.x
        if a.decided:
            break
    if lyapunov and a.motion in ("quasi-periodic", "chaotic") and np.isfinite(a.frequency):
        from railsim.analysis.lyapunov import lyapunov_spectrum

        ly = lyapunov_spectrum(model.with_params(params or {}), x[0], t_end=record, dt=dt, k=1)
        a = resolve_with_lyapunov(a, float(ly.exponents[0]), 1.0 / a.frequency, record)
    return a
