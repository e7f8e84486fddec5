"""Hunting followed in speed by an ensemble of trajectories: a nonlinear critical speed that does not hinge on one run.

In: the vehicle, the speed at which to look for hunting, the path's step and
the ensemble's settings.
Out: :class:`EnsemblePath` — the nonlinear critical speed (the lowest speed
at which any member of the ensemble keeps a hunting attractor, bracketed
by bisection on the whole ensemble), its spread over the members and the
two step sizes, the attractor there, and the attractors of every member at
every speed computed (the branch of the paper's Fig. 8).

Why an ensemble.  The large hunting motions of this vehicle are not always
periodic (the bogies unlock, the motion is quasi-periodic or chaotic), and
near the fold of the cycles the transients are long.  One trajectory
followed down in speed then collapses, or not, at a speed that depends on
the round-off of its start (a different BLAS kernel in the equilibrium's
Newton steps moves it by 1e-16): its critical speed is a sample, not a
property of the vehicle.  Here every speed is looked at by an ensemble
(:func:`railsim.running.ensemble.integrate_ensemble`, one C call on threads over
the members) and every member is classified on its whole settled record
(:mod:`railsim.stability.attractors`), so the answer changes only where the
attractor itself ends.

The method, step by step:

1. *Members at the start speed.*  The standard disturbances of the
   equilibrium (3 mm on the leading wheelset, the paper's; each bogie and
   both bogies displaced by 7 mm and yawed by 3 mrad) and seeded random
   bogie-wide disturbances up to those amounts, at least
   :attr:`EnsembleSettings.members` in all, are run until each is
   classified (:func:`look`).  The hunting ones are the ensemble; the
   distinct attractors among them are its branches.
2. *Followed down in speed.*  At each speed of the path the living members
   continue from their last states.  Half of them (group 0) take every step
   of the path, the other half (group 1) every second step, so the path is
   followed with two step sizes at once.  A member that keeps a hunting
   attractor lives on; one that collapses (equilibrium, or a diverged or
   lifting run) while others hunt is replaced by a seeded small random
   perturbation (:attr:`EnsembleSettings.perturbation` of each state's
   half range) of a hunting member of its group, so the ensemble keeps its
   size while the attractor lives.  The path stops at the first speed at
   which no member hunts.
3. *Bisection on the ensemble.*  The members of group 1 last seen above
   the last speed with a hunting member are run there first (their own
   step ends there).  Then, between that speed and the first without, the
   whole ensemble (each member from its own last hunting state) is run at
   the middle, and the bracket halves towards the side where some member
   hunts, down to :attr:`EnsembleSettings.refine`.
4. *Result.*  The critical speed is the middle of the final bracket; each
   member's own critical speed is the middle of its own bracket (its lowest
   hunting speed and the highest speed below it where it collapsed), and
   the spread is their lowest and highest over the members of the critical
   branch that took part in the bisection, both groups.  Members that fell
   off the branch on the way, while others kept it, are listed apart
   (:attr:`EnsemblePath.fell_off`): the path's dependence on the history of
   a member, not the position of the fold.

Speeds are SI (m/s) everywhere; progress lines (stderr) are in km/h.
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass, field, replace

import numpy as np

from railsim.errors import InputError
from railsim.model.state_roles import bogie_dofs, leading_wheelset_lateral, state_roles, wheelset_lateral
from railsim.running.ensemble import Watch, integrate_ensemble
from railsim.running.vehicle_checks import FLANGE_LIMIT
from railsim.stability.attractors import Attractor, classify
from railsim.stability.motions import bogie_disturbance
from railsim.units import from_kmh, kmh

__all__ = [
    "EnsemblePath",
    "EnsembleSettings",
    "Look",
    "Member",
    "characterise",
    "follow_hunting",
    "look",
    "run_members",
    "start_members",
]


@dataclass(frozen=True)
class EnsembleSettings:
    """How the ensemble looks at a speed and follows the path.

    Attributes
    ----------
    members : int
        Members of the ensemble (at least 8: the standard disturbances and seeded random ones).
    seed : int
        Seed of the random disturbances and perturbations (the same seed gives the same answer on any machine).
    perturbation : float
        Size of the random perturbation of a replacement member, relative to each state's half range.
    refine : float
        Width of the final bracket [m/s] (default 0.25 km/h).
    dt : float
        RK4 step [s] (the paper's 1e-4 s).
    settle_cycles, record_cycles : float
        Cycles of the motion simulated before the record and in it (at least
        ``min_settle`` and ``min_record`` seconds).
    min_settle, min_record : float
        [s].
    first_settle, first_record : float
        Settling and record of the first look from a disturbance, before the frequency is known [s].
    looks : int
        Records per speed at most for a member the record cannot classify yet (see :mod:`railsim.stability.attractors`).
    equilibrium_size, hunting_size : float
        Largest wheelset half range of a motion that has died out, smallest of a hunting motion [m].
    collapse : float
        A member whose motion falls below this fraction of its size at the
        last speed has left the attractor it followed (see :class:`Look`).
    flange_limit : float
        A wheelset beyond this [m] has left the contact table (``diverged``).
    start_perturbation : float
        Relative size of a seeded random perturbation of the equilibrium the
        disturbances start from (for invariance tests: the answer must not
        move when the start moves by 1e-12).
    jitter : int or None
        Seed of relative 1e-12 perturbations of the start state of every
        member at every speed, standing in for another machine's round-off
        of the linear algebra along the way (for invariance tests); None: none.
    threads : int or None
        Threads of the ensemble calls (default: the CPUs available).
    """

    members: int = 8
    seed: int = 0
    perturbation: float = 1e-3
    refine: float = from_kmh(0.25)
    dt: float = 1e-4
    settle_cycles: float = 4.0
    record_cycles: float = 16.0
    min_settle: float = 0.25
    min_record: float = 0.75
    first_settle: float = 3.0
    first_record: float = 4.0
    looks: int = 6
    equilibrium_size: float = 1e-5
    hunting_size: float = 5e-5
    collapse: float = 0.3
    flange_limit: float = FLANGE_LIMIT
    start_perturbation: float = 0.0
    jitter: int | None = None
    threads: int | None = None

    def __post_init__(self) -> None:
        if self.members < 2:
            raise InputError(f"an ensemble needs at least 2 members, got {self.members}")
        if not self.refine > 0:
            raise InputError(f"refine must be positive [m/s], got {self.refine!r}")
        if self.looks < 1:
            raise InputError(f"looks must be >= 1, got {self.looks!r}")


@dataclass
class Member:
    """One trajectory of the ensemble.

    Attributes
    ----------
    ident : int
        Its number (in order of creation).
    origin : str
        How it started (a disturbance, or a perturbed copy of another member).
    group : int
        0: takes every step of the path; 1: every second step.
    branch : int
        The attractor it started on (index into :attr:`EnsemblePath.branches`), -1 before the start's verdict.
    state : numpy.ndarray
        Its last hunting state (the start state before the first look).
    speed : float
        The speed of that state [m/s].
    section : str
        Its Poincaré section state (the wheelset that hunts most).
    section_value : float
        The section's value (the middle of that wheelset's motion in the last record) [m].
    frequency : float
        Returns to the section per second in its last record [Hz] (NaN before the first).
    alive : bool
        Still hunting (or not yet classified).
    hunted : list of float
        Speeds at which it kept a hunting attractor [m/s].
    collapsed : list of float
        Speeds at which it did not [m/s].
    attractor : Attractor or None
        Its last verdict.
    reference : float or None
        Size of the attractor it kept at its last hunting speed [m] (what a collapse is measured against).
    bisected : bool
        Whether it took part in the bisection (it followed the branch to the end of the path).
    """

    ident: int
    origin: str
    group: int
    branch: int
    state: np.ndarray
    speed: float
    section: str
    section_value: float
    frequency: float = float("nan")
    alive: bool = True
    hunted: list[float] = field(default_factory=list)
    collapsed: list[float] = field(default_factory=list)
    attractor: Attractor | None = None
    reference: float | None = None
    bisected: bool = False

    @property
    def closed(self) -> bool:
        """Whether it was seen to collapse below its lowest hunting speed (its own bracket is closed)."""
        return bool(self.hunted) and any(v < min(self.hunted) for v in self.collapsed)

    @property
    def critical(self) -> float | None:
        """The middle of its own bracket: its lowest hunting speed and the highest speed below it where it
        did not hunt (its lowest hunting speed when it never collapsed below) [m/s]."""
        if not self.hunted:
            return None
        low = min(self.hunted)
        below = [v for v in self.collapsed if v < low]
        return 0.5 * (low + max(below)) if below else low


@dataclass
class Look:
    """The ensemble at one speed: each member's verdict.

    Attributes
    ----------
    speed : float
        [m/s].
    members : list of int
        The members run (idents).
    attractors : list of Attractor
        Their verdicts, in the same order.
    states : list of numpy.ndarray
        Their end states.
    kept : list of bool
        Whether each member keeps the hunting attractor it followed: a hunting
        attractor of at least ``collapse`` (30 %) of the size it had at the
        last speed (one that fell onto a much smaller motion has left the
        branch it followed, though that motion may go on).
    simulated : float
        Simulated seconds over all members.
    phase : str
        ``start``, ``path`` or ``bisect``.
    """

    speed: float
    members: list[int]
    attractors: list[Attractor]
    states: list[np.ndarray]
    kept: list[bool]
    simulated: float
    phase: str = "path"

    @property
    def hunting(self) -> bool:
        """Whether any member run here keeps its hunting attractor."""
        return any(self.kept)

    def __add__(self, other: Look) -> Look:
        """The two looks at the same speed as one."""
        return Look(
            self.speed,
            self.members + other.members,
            self.attractors + other.attractors,
            self.states + other.states,
            self.kept + other.kept,
            self.simulated + other.simulated,
            self.phase,
        )


@dataclass
class EnsemblePath:
    """The hunting ensemble followed down in speed.

    Attributes
    ----------
    speed : float or None
        The nonlinear critical speed [m/s]: the middle of ``bracket``; None
        when some member still hunted at the lowest speed of the path.
    bracket : tuple of float or None
        (the highest speed below the last hunting one at which no member
        hunted, the lowest speed at which some member hunted) [m/s].
    spread : tuple of float or None
        The lowest and highest of the members' own critical speeds (:attr:`Member.critical`) on the critical
        branch, over the members that followed it to the bisection (both step sizes) and whose own bracket is
        closed [m/s]; members that fell off the branch on the way are in ``fell_off``.
    attractor : Attractor or None
        The attractor of the member that hunted at the lowest speed, there.
    members : list of Member
        Every member that took part (replacements included).
    looks : list of Look
        Every speed looked at, in the order computed.
    branches : list of Attractor
        The distinct attractors at the start speed (the branches followed).
    start_speed : float
        [m/s].
    critical_branch : int
        Index into ``branches`` of the branch that hunted lowest (-1 without one).
    runs : int
        Ensemble calls.
    simulated : float
        Simulated seconds over all members.
    wall_s : float
    critical_state : numpy.ndarray or None
        The state of the member that hunted lowest, at that speed (a point on ``attractor``).
    critical_member : Member or None
        That member.
    fell_off : list of tuple
        (member, the speed where it last kept the branch, the speed where it
        fell off) [m/s] for the members that left the branch on the path
        while others kept it.
    """

    speed: float | None
    bracket: tuple[float, float] | None
    spread: tuple[float, float] | None
    attractor: Attractor | None
    members: list[Member]
    looks: list[Look]
    branches: list[Attractor]
    start_speed: float
    critical_branch: int = -1
    runs: int = 0
    simulated: float = 0.0
    wall_s: float = 0.0
    critical_state: np.ndarray | None = None
    critical_member: Member | None = None
    fell_off: list[tuple[int, float, float]] = field(default_factory=list)

    def hunting_looks(self) -> list[Look]:
        """The looks with a hunting member, in decreasing speed."""
        return sorted((lk for lk in self.looks if lk.hunting), key=lambda lk: -lk.speed)


def _log(progress: bool, text: str) -> None:
    if progress:
        sys.stderr.write(text + "\n")
        sys.stderr.flush()


def _watch(model, settings: EnsembleSettings) -> Watch:
    roles = state_roles(model)
    wheelsets = wheelset_lateral(model)
    return Watch(
        watch=tuple(roles.lateral()),
        guard=tuple(wheelsets),
        flange_limit=settings.flange_limit,
        diverge_limit=10.0 * settings.flange_limit,
        section=leading_wheelset_lateral(model),
        section_direction=-1,
    )


def _timing(frequencies: list[float], settings: EnsembleSettings, look_index: int) -> tuple[float, float]:
    """(settle, record) [s] of a look at members of these frequencies: whole cycles of the slowest.

    The first look from a disturbance (``look_index`` 0, no frequency known)
    uses ``first_settle`` and ``first_record``; a later one without a known
    frequency doubles the record each time.
    """
    known = [f for f in frequencies if np.isfinite(f) and f > 0]
    if len(known) < len(frequencies):
        return settings.first_settle, settings.first_record * 2.0**look_index
    f = min(known)
    return max(settings.min_settle, settings.settle_cycles / f), max(settings.min_record, settings.record_cycles / f)


def _jittered(x: np.ndarray, rng: np.random.Generator | None) -> np.ndarray:
    if rng is None:
        return x
    return x * (1.0 + 1e-12 * rng.standard_normal(x.size))


def look(
    model,
    speed: float,
    members: list[Member],
    settings: EnsembleSettings,
    *,
    phase: str = "path",
    flange_clearance: float | None = None,
    jitter: np.random.Generator | None = None,
) -> Look:
    """Run ``members`` at ``speed`` [m/s] from their states until each is classified (:func:`run_members`)."""
    verdicts, states, kept, simulated = run_members(
        model, [speed] * len(members), members, settings, flange_clearance=flange_clearance, jitter=jitter
    )
    return Look(speed, [m.ident for m in members], verdicts, states, kept, simulated, phase)


def run_members(
    model,
    speeds: list[float],
    members: list[Member],
    settings: EnsembleSettings,
    *,
    flange_clearance: float | None = None,
    jitter: np.random.Generator | None = None,
) -> tuple[list[Attractor], list[np.ndarray], list[bool], float]:
    """Run each member at its own speed [m/s] from its state until each is classified, in one ensemble.

    Each member is simulated for a settling time and a record (whole cycles
    of the slowest member's motion, :func:`_timing`; members whose frequency
    is not known yet, as from a disturbance, get ``first_settle`` and
    ``first_record``) and classified by :func:`railsim.stability.attractors.classify`;
    members the record cannot classify yet continue for another record, with
    the section re-centred on the middle of their motion, up to
    ``settings.looks`` records (the last one final).  Each member's section
    and frequency are updated for its next speed; what a verdict means for
    the member is the caller's.

    Returns
    -------
    (verdicts, end states, kept, simulated seconds)
        ``kept``: whether each member keeps its hunting attractor (see :class:`Look`).
    """
    watch = _watch(model, settings)
    size_states = tuple(wheelset_lateral(model))
    X = np.array([_jittered(np.asarray(m.state, dtype=float), jitter) for m in members])
    sections = [m.section for m in members]
    values = np.array([m.section_value for m in members], dtype=float)
    freqs = [m.frequency for m in members]
    references = [m.reference for m in members]
    history: list[list[tuple[float, float]]] = [[] for _ in members]
    verdicts: list[Attractor | None] = [None] * len(members)
    ends: list[np.ndarray | None] = [None] * len(members)
    todo = list(range(len(members)))
    simulated = 0.0
    lateral = list(watch.watch)
    for k in range(settings.looks):
        settle, record = _timing([freqs[i] for i in todo], settings, k)
        if k > 0:
            settle = 0.0
        r = integrate_ensemble(
            model,
            X[todo],
            t_end=settle + record,
            params=[{"V": speeds[i]} for i in todo],
            dt=settings.dt,
            record_from=settle,
            watch=watch,
            section_values=values[todo],
            section_states=[sections[i] for i in todo],
            threads=settings.threads,
        )
        simulated += len(todo) * (settle + record)
        final = k == settings.looks - 1
        still = []
        for j, i in enumerate(todo):
            a = classify(
                r,
                j,
                size_states=size_states,
                equilibrium_size=settings.equilibrium_size,
                hunting_size=settings.hunting_size,
                flange_clearance=flange_clearance,
                reference=references[i],
                collapse=settings.collapse,
                history=tuple(history[i]),
                final=final,
            )
            history[i].append((a.level, a.level_se))
            ends[i] = r.x[j].copy()
            X[i] = r.x[j]
            if a.hunting and np.isfinite(a.frequency):  # a decaying motion's few returns say nothing of the cycle
                freqs[i] = a.frequency
            # the next record's section: the wheelset that moves most, through the middle of its motion
            amp = 0.5 * (r.record_max[j] - r.record_min[j])
            best = max(size_states, key=lambda s: amp[lateral.index(s)])
            sections[i] = best
            values[i] = 0.5 * (r.record_max[j][lateral.index(best)] + r.record_min[j][lateral.index(best)])
            verdicts[i] = a
            if not a.decided:
                still.append(i)
        todo = still
        if not todo:
            break
    for i, m in enumerate(members):  # the section of the next speed, as this one ended
        m.section, m.section_value, m.frequency = sections[i], float(values[i]), freqs[i]
    done = [v for v in verdicts if v is not None]
    kept = [a.hunting and (ref is None or a.size >= settings.collapse * ref) for a, ref in zip(done, references)]
    return done, [e for e in ends if e is not None], kept, simulated




def _same_attractor(a: Attractor, b: Attractor) -> bool:
    """Frequencies within 10 % and every amplitude within 30 % of the larger size (distinct cycles told apart)."""
    fa, fb = a.frequency, b.frequency
    if np.isfinite(fa) and np.isfinite(fb) and abs(fa - fb) > 0.1 * max(fa, fb):
        return False
    scale = max(a.size, b.size)
    return all(abs(a.amplitudes.get(n, 0.0) - b.amplitudes.get(n, 0.0)) <= 0.3 * scale for n in a.amplitudes)


def start_members(model, x_eq: np.ndarray, settings: EnsembleSettings) -> list[Member]:
    """The members at the start: the standard disturbances of ``x_eq`` and seeded random bogie-wide ones.

    3 mm on the leading wheelset (the paper's), each bogie and both bogies
    displaced 7 mm and yawed 3 mrad (wheelsets and frame together), then
    random bogie-wide disturbances (each bogie's lateral displacement
    uniform in ±7 mm, its yaw in ±3 mrad) up to ``settings.members``.  A
    vehicle without bogies gets the first and random ones on its wheelsets.
    """
    lead = leading_wheelset_lateral(model)
    rng = np.random.default_rng(settings.seed)
    starts: list[tuple[str, np.ndarray]] = []
    x3 = np.array(x_eq, dtype=float)
    x3[model.state_index(lead)] += 3e-3
    starts.append(("wheelset 1 by 3 mm", x3))
    bogies = sorted(bogie_dofs(model))
    for b in bogies:
        starts.append((f"bogie {b} 7 mm / 3 mrad", bogie_disturbance(model, x_eq, bogies=(b,))))
    if len(bogies) >= 2:
        starts.append(("both bogies 7 mm / 3 mrad", bogie_disturbance(model, x_eq, bogies=tuple(bogies))))
    wheelsets = wheelset_lateral(model)
    while len(starts) < settings.members:
        x = np.array(x_eq, dtype=float)
        if bogies:
            dofs = bogie_dofs(model)
            for b in bogies:
                lat, yaw = rng.uniform(-7e-3, 7e-3), rng.uniform(-3e-3, 3e-3)
                ys, psis = dofs[b]
                for n in ys:
                    x[model.state_index(n)] += lat
                for n in psis:
                    x[model.state_index(n)] += yaw
        else:
            for n in wheelsets:
                x[model.state_index(n)] += rng.uniform(-5e-3, 5e-3)
        starts.append((f"random bogie-wide disturbance {len(starts) + 1} (seed {settings.seed})", x))
    section_value = float(x_eq[model.state_index(lead)])
    return [
        Member(k, label, k % 2, -1, x, float("nan"), lead, section_value) for k, (label, x) in enumerate(starts)
    ]


def perturbed_member(model, parent: Member, ident: int, rng: np.random.Generator, settings: EnsembleSettings,
               scale: np.ndarray, speed: float) -> Member:
    """A new member: ``parent``'s state plus a seeded random perturbation of ``settings.perturbation`` × ``scale``."""
    x = parent.state + settings.perturbation * scale * rng.standard_normal(parent.state.size)
    return Member(
        ident,
        f"perturbed copy of member {parent.ident} at {kmh(speed):.2f} km/h",
        parent.group,
        parent.branch,
        x,
        speed,
        parent.section,
        parent.section_value,
        parent.frequency,
        hunted=[speed],
        reference=parent.reference,
    )


def state_scale(model, states: list[np.ndarray]) -> np.ndarray:
    """Half range of every state over ``states`` (points on the attractor), floored at 1e-9 × the largest
    position's; the spin angles, which drift, get the scale of their rates."""
    X = np.array(states)
    half = 0.5 * (X.max(axis=0) - X.min(axis=0)) if len(states) > 1 else np.abs(X[0]) * 1e-3
    for k, info in enumerate(model.state_info):
        if info.get("spin") and info["kind"] == "position":
            half[k] = 0.0
    return np.maximum(half, 1e-9 * max(float(np.max(half)), 1e-12))


class _Ensemble:
    """The living members and the bookkeeping of replacements."""

    def __init__(self, model, settings: EnsembleSettings, members: list[Member]) -> None:
        self.model, self.settings = model, settings
        self.all = list(members)
        self.rng = np.random.default_rng(settings.seed + 1)
        self.next_id = max(m.ident for m in members) + 1

    @property
    def alive(self) -> list[Member]:
        return [m for m in self.all if m.alive]

    def apply(self, lk: Look, *, kill: bool) -> None:
        """Record the verdicts of ``lk``; with ``kill``, members that did not hunt die (when some other did)."""
        by_id = {m.ident: m for m in self.all}
        for ident, a, x, kept in zip(lk.members, lk.attractors, lk.states, lk.kept):
            m = by_id[ident]
            m.attractor = a
            if kept:
                m.hunted.append(lk.speed)
                m.state, m.speed, m.reference = x, lk.speed, a.size
            else:
                m.collapsed.append(lk.speed)
                if kill:
                    m.alive = False

    def replenish(self, lk: Look, *, bisected: bool = False) -> None:
        """Replace the dead by perturbed copies of the members that hunted in ``lk`` (same group where possible)."""
        by_id = {m.ident: m for m in self.all}
        hunters = [by_id[i] for i, kept in zip(lk.members, lk.kept) if kept]
        if not hunters:
            return
        scale = state_scale(self.model, [h.state for h in hunters] + [s for s in lk.states])
        while len(self.alive) < self.settings.members:
            counts = [sum(1 for m in self.alive if m.group == g) for g in (0, 1)]
            group = int(np.argmin(counts))
            pool = [h for h in hunters if h.group == group] or hunters
            parent = pool[int(self.rng.integers(len(pool)))]
            child = perturbed_member(self.model, parent, self.next_id, self.rng, self.settings, scale, lk.speed)
            child.group = group
            child.bisected = bisected
            self.next_id += 1
            self.all.append(child)


def follow_hunting(
    model,
    start: float,
    lowest: float,
    step: float,
    *,
    x_eq: np.ndarray | None = None,
    members: list[Member] | None = None,
    settings: EnsembleSettings | None = None,
    flange_clearance: float | None = None,
    progress: bool = False,
    follow: bool = True,
) -> EnsemblePath:
    """Find hunting at ``start`` and follow it down to its end with an ensemble (see the module docstring).

    Parameters
    ----------
    model : VehicleModel
        The vehicle; not changed (each member's speed is its own parameter vector).
    start : float
        Speed at which the ensemble starts [m/s].
    lowest : float
        Lowest speed of the path [m/s].
    step : float
        Step of the path [m/s] (group 1 of the members takes twice this).
    x_eq : numpy.ndarray, optional
        The equilibrium at ``start`` (for the standard disturbances and the section); needed without ``members``.
    members : list of Member, optional
        Members already hunting at ``start`` (e.g. from a look of the caller's); default :func:`start_members`.
    settings : EnsembleSettings, optional
    flange_clearance : float, optional
        Lateral displacement of flange contact [m] (``flange-bounded`` attractors).
    progress : bool
        A line per speed on stderr (km/h).
    follow : bool
        False: only the look at ``start`` (the branches there, no path).

    Returns
    -------
    EnsemblePath
        ``speed`` None with ``branches`` empty when nothing hunts at ``start``.
    """
    settings = settings or EnsembleSettings()
    if not (step > 0 and lowest < start):
        raise InputError("follow_hunting: need step > 0 and lowest < start")
    wall = time.perf_counter()
    jitter = np.random.default_rng(settings.jitter) if settings.jitter is not None else None
    looks: list[Look] = []
    if members is None:
        if x_eq is None:
            raise InputError("follow_hunting: give x_eq (the equilibrium at start) or members")
        x_start = np.asarray(x_eq, dtype=float)
        if settings.start_perturbation:
            noise = np.random.default_rng(settings.seed + 2).standard_normal(x_start.size)
            x_start = x_start * (1.0 + settings.start_perturbation * noise)
        members = start_members(model, _jittered(x_start, jitter), settings)
        lk = look(model, start, members, settings, phase="start", flange_clearance=flange_clearance, jitter=jitter)
        looks.append(lk)
        for m, a, x in zip(members, lk.attractors, lk.states):
            m.attractor, m.state, m.speed = a, x, start
            m.reference = a.size if a.hunting else None
            m.alive = a.hunting
            (m.hunted if a.hunting else m.collapsed).append(start)
        _log(progress, f"  {kmh(start):7.2f} km/h: " + _summary(lk))
    branches = _branches(members)
    ens = _Ensemble(model, settings, members)
    runs = 1 if looks else 0
    if not branches or not follow:
        return EnsemblePath(None, None, None, None, ens.all, looks, branches, start, -1, runs,
                            sum(lk.simulated for lk in looks), time.perf_counter() - wall)
    if looks:
        ens.replenish(looks[-1])
    # the path
    speeds = np.arange(start - step, lowest - 1e-9, -step)
    hi, lo = start, None
    for k, v in enumerate(speeds, start=1):
        alive = ens.alive
        run = [m for m in alive if m.group == 0 or k % 2 == 0]
        lk = look(model, float(v), run, settings, phase="path", flange_clearance=flange_clearance, jitter=jitter)
        runs += 1
        if not lk.hunting and len(run) < len(alive):  # group 0 collapsed: look at group 1 here too
            rest = [m for m in alive if m not in run]
            lk = lk + look(model, float(v), rest, settings, phase="path", flange_clearance=flange_clearance,
                           jitter=jitter)
            runs += 1
        looks.append(lk)
        _log(progress, f"  path {kmh(v):7.2f} km/h: " + _summary(lk))
        if lk.hunting:
            ens.apply(lk, kill=True)
            ens.replenish(lk)
            hi = float(v)
        else:
            ens.apply(lk, kill=False)
            lo = float(v)
            break
    if lo is None:
        return _result(ens, looks, branches, start, None, runs, wall)
    # members of group 1 last seen above the last hunting speed catch up with it (their own step ends there)
    lagging = [m for m in ens.alive if m.speed > hi]
    if lagging:
        lk = look(model, hi, lagging, settings, phase="path", flange_clearance=flange_clearance, jitter=jitter)
        runs += 1
        looks.append(lk)
        _log(progress, f"  path {kmh(hi):7.2f} km/h (group 1): " + _summary(lk))
        ens.apply(lk, kill=True)
        ens.replenish(lk)
    for m in ens.alive:
        m.bisected = True
    # bisection on the whole ensemble
    while hi - lo > settings.refine:
        mid = 0.5 * (hi + lo)
        lk = look(model, mid, ens.alive, settings, phase="bisect", flange_clearance=flange_clearance, jitter=jitter)
        runs += 1
        looks.append(lk)
        _log(progress, f"  bisect {kmh(mid):7.2f} km/h: " + _summary(lk))
        if lk.hunting:
            ens.apply(lk, kill=True)
            ens.replenish(lk, bisected=True)
            hi = mid
        else:
            ens.apply(lk, kill=False)
            lo = mid
    return _result(ens, looks, branches, start, (lo, hi), runs, wall)


def _summary(lk: Look) -> str:
    """'3 of 8 hunting (periodic 20.81 Hz, 0.98 mm); 5 equilibrium' for a progress line."""
    hunting = [a for a, k in zip(lk.attractors, lk.kept) if k]
    kinds: dict[str, int] = {}
    for a, k in zip(lk.attractors, lk.kept):
        if not k:
            name = f"{a.kind} {1e3 * a.size:.2f} mm" if a.hunting else a.kind
            kinds[name] = kinds.get(name, 0) + 1
    text = f"{len(hunting)} of {len(lk.attractors)} hunting"
    if hunting:
        big = max(hunting, key=lambda a: a.size)
        text += f" ({big.kind} {big.frequency:.2f} Hz, {1e3 * big.size:.2f} mm)"
    if kinds:
        text += "; " + ", ".join(f"{n} {k}" for k, n in kinds.items())
    return text


def _branches(members: list[Member]) -> list[Attractor]:
    """The distinct hunting attractors among the members; each member's ``branch`` is set."""
    branches: list[Attractor] = []
    for m in members:
        a = m.attractor
        if a is None or not a.hunting:
            continue
        for k, b in enumerate(branches):
            if _same_attractor(a, b):
                m.branch = k
                break
        else:
            m.branch = len(branches)
            branches.append(a)
    return branches


def _result(ens: _Ensemble, looks: list[Look], branches: list[Attractor], start: float,
            bracket: tuple[float, float] | None, runs: int, wall: float) -> EnsemblePath:
    members = ens.all
    lowest_member = min((m for m in members if m.hunted), key=lambda m: min(m.hunted), default=None)
    critical_branch = lowest_member.branch if lowest_member is not None else -1
    attractor = state = None
    if lowest_member is not None:
        low = min(lowest_member.hunted)
        for lk in looks:
            if lk.speed == low and lowest_member.ident in lk.members:
                attractor = lk.attractors[lk.members.index(lowest_member.ident)]
                state = lk.states[lk.members.index(lowest_member.ident)]
    own = [m.critical for m in members if m.branch == critical_branch and m.closed and m.bisected]
    spread = (min(own), max(own)) if own and bracket is not None else None
    speed = None if bracket is None else 0.5 * (bracket[0] + bracket[1])
    return EnsemblePath(
        speed,
        bracket,
        spread,
        attractor,
        members,
        looks,
        branches,
        start,
        critical_branch,
        runs,
        float(sum(lk.simulated for lk in looks)),
        time.perf_counter() - wall,
        state,
        lowest_member,
        [
            (m.ident, min(m.hunted), max(v for v in m.collapsed if v < min(m.hunted)))
            for m in members
            if not m.bisected and not m.alive and m.closed
        ],
    )


def characterise(
    model,
    member: Member,
    speed: float,
    settings: EnsembleSettings | None = None,
    *,
    cycles: float = 80.0,
    lyapunov: bool = True,
    flange_clearance: float | None = None,
) -> Attractor | None:
    """The attractor of ``member`` at ``speed`` [m/s] from a long record, with its largest Lyapunov exponent.

    The member (its state, section and frequency as a path left them) is
    looked at again (:func:`look`) with records of ``cycles`` cycles (at
    least 10 s), two at most; a hunting motion that is not periodic gets the
    largest Lyapunov exponent from the variational equations over one record
    (:func:`railsim.analysis.lyapunov_spectrum`: the independent check of
    quasi-periodic against chaotic, :func:`railsim.stability.attractors.resolve_with_lyapunov`).
    Returns None when the long look does not keep the hunting motion (near
    a fold the motion may linger for a short look and decay over a long one).
    """
    from railsim.analysis.lyapunov import lyapunov_spectrum
    from railsim.stability.attractors import resolve_with_lyapunov

    settings = replace(settings or EnsembleSettings(), record_cycles=cycles, min_record=10.0, looks=2)
    probe = replace(member, hunted=list(member.hunted), collapsed=list(member.collapsed))
    lk = look(model, speed, [probe], settings, phase="characterise", flange_clearance=flange_clearance)
    a = lk.attractors[0]
    if not lk.kept[0]:
        return None
    if not lyapunov or a.motion not in ("quasi-periodic", "chaotic") or not np.isfinite(a.frequency):
        return a
    averaged = max(10.0, cycles / a.frequency)
    ly = lyapunov_spectrum(model.with_params(V=speed), lk.states[0], t_end=averaged, dt=settings.dt, k=1)
    return resolve_with_lyapunov(a, float(ly.exponents[0]), 1.0 / a.frequency, averaged)
