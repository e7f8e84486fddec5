"""The bifurcation diagram over the whole requested range: every attractor found, both branches of every cycle.

In: the vehicle and a grid of speeds.
Out: :class:`BifurcationDiagram` — the equilibrium's stability on the grid,
the linear critical speed (as ``railsim stability`` gives it), and every
distinct hunting branch in the range: its attractors at the grid speeds
where it exists (found by simulation), its fold refined by bisection on an
ensemble where it ends inside the range, and, for a periodic branch, the
periodic orbits continued by shooting through the fold (stable and
unstable parts, Floquet multipliers).

How every attractor in the range is found:

1. *Fresh looks*, batched: at every speed of the grid the standard
   disturbances of that speed's equilibrium
   (:func:`railsim.stability.hunting.start_members`), all speeds in one ensemble.
2. *Down sweep*: from the highest speed down the grid, the hunting members
   followed from speed to speed (:func:`railsim.stability.hunting.run_members`), the
   fresh hunting members of each speed joining them.
3. *Up sweep*: the same from the lowest speed up, which finds the branches
   that continuation from below reaches (hysteresis) and the ones born at
   a Hopf point.
4. *Branches*: the attractors of each speed are told apart (frequency
   the same bogies hunting, sizes within 35 %, periodic ones within 10 % in
   frequency); attractors at neighbouring speeds that a member carried from
   one to the other (sizes within 50 %) are one branch.  Duplicates (the same attractor reached from several
   disturbances, or by both sweeps) are one.
5. *Folds*: a branch that ends inside the range is bisected on an ensemble
   of its members (:func:`railsim.stability.hunting.follow_hunting`'s bisection) to
   0.25 km/h.
6. *Shooting*: each branch that is periodic somewhere is continued by
   shooting (:func:`railsim.stability.critical.shooting`) from its lowest periodic
   point, through its fold and on along the unstable branch as far as the
   continuation goes; where it cannot, a note says why.

Speeds are SI (m/s); notes and progress lines are in km/h.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass, field

import numpy as np

from railsim.errors import InputError
from railsim.model.state_roles import wheelset_lateral
from railsim.stability.attractors import Attractor
from railsim.stability.hunting import EnsembleSettings, Member, run_members, start_members
from railsim.stability.motions import branch_name, flange_clearance
from railsim.units import kmh

__all__ = ["AttractorBranch", "BifurcationDiagram", "BranchPoint", "bifurcation_diagram"]


@dataclass
class BranchPoint:
    """A branch's attractor at one speed of the grid.

    Attributes
    ----------
    speed : float
        [m/s].
    attractor : Attractor
        The verdict of the member kept (the largest of those on the branch there).
    state : numpy.ndarray
        A point on it (that member's end state).
    found_by : set of str
        ``fresh`` (from a disturbance at this speed), ``down``, ``up`` (carried by a sweep).
    """

    speed: float
    attractor: Attractor
    state: np.ndarray
    found_by: set[str] = field(default_factory=set)


@dataclass
class AttractorBranch:
    """One hunting branch of the diagram.

    Attributes
    ----------
    name : str
        E.g. ``bogie hunting 1.41 Hz, 4.60 mm (periodic)``.
    points : list of BranchPoint
        The attractor at each grid speed where the branch exists, increasing speed.
    fold : float or None
        Where the branch ends below [m/s], refined by bisection (None: it
        reaches the lowest speed of the grid).
    fold_bracket : tuple of float or None
        [m/s].
    end_above : bool
        The branch ends below the highest speed of the grid (it is not
        found there): it folds, or jumps onto another, above.
    path : CriticalSpeedResult
        The simulated branch in the form of :mod:`railsim.stability.critical` (points, fold, bracket).
    shooting : CriticalSpeedResult or None
        The periodic orbits continued by shooting (stable and unstable), or None.
    ensemble : EnsemblePath or None
        The bisection of the lower end (members, spread).
    hopf : CriticalSpeedResult or None
        The periodic orbits born at the Hopf point that meet this branch's fold (its unstable part), when the
        shooting from the branch has its own result.
    notes : list of str
    """

    name: str
    points: list[BranchPoint]
    fold: float | None = None
    fold_bracket: tuple[float, float] | None = None
    end_above: bool = False
    path: object = None
    shooting: object = None
    ensemble: object = None
    hopf: object = None
    notes: list[str] = field(default_factory=list)


@dataclass
class BifurcationDiagram:
    """Hunting amplitudes versus speed over the whole range (the paper's Fig. 8).

    Attributes
    ----------
    speeds : numpy.ndarray
        The grid [m/s], increasing.
    branches : list of (HuntingBranch, CriticalSpeedResult or None, CriticalSpeedResult or None)
        Per branch (as :mod:`railsim.stability.critical` names them): the simulated
        branch with its fold, and the shooting continuation.
    attractor_branches : list of AttractorBranch
        The same with every point's attractor.
    equilibrium_stable : numpy.ndarray
        Linear stability of the equilibrium at each grid speed.
    linear_speed : float or None
        The linear critical speed [m/s] of ``railsim stability`` (None: none).
    linear : StabilityReport or None
    notes : list of str
    simulated : float
        Simulated seconds over all members.
    bifurcation_type : str or None
        ``subcritical`` or ``supercritical`` for the lowest fold against the
        linear critical speed (:func:`railsim.stability.critical.bifurcation_type`).
    """

    speeds: np.ndarray
    branches: list
    attractor_branches: list[AttractorBranch]
    equilibrium_stable: np.ndarray
    linear_speed: float | None
    linear: object = None
    notes: list[str] = field(default_factory=list)
    simulated: float = 0.0
    bifurcation_type: str | None = None

    @property
    def critical(self) -> AttractorBranch | None:
        """The branch with the lowest fold inside the range (None: none folds inside it)."""
        folded = [b for b in self.attractor_branches if b.fold is not None]
        return min(folded, key=lambda b: b.fold) if folded else None

    @property
    def critical_speed(self) -> float | None:
        """The lowest fold inside the range [m/s]: the nonlinear critical speed when the range holds it."""
        c = self.critical
        return None if c is None else c.fold


def _log(progress: bool, text: str) -> None:
    if progress:
        sys.stderr.write(text + "\n")
        sys.stderr.flush()


def _pattern(a: Attractor, wheelsets: tuple[str, ...]) -> tuple[bool, ...]:
    """Which wheelsets take part in the motion (half range at least 30 % of its size)."""
    return tuple(a.amplitudes.get(n, 0.0) >= 0.3 * a.size for n in wheelsets)


def _alike(a: Attractor, b: Attractor, wheelsets: tuple[str, ...], size_tol: float = 0.35) -> bool:
    """The same attractor: the same wheelsets take part (the same bogies hunt), sizes within ``size_tol`` of the
    larger one, and, for two periodic ones, frequencies within 10 %.  The amplitudes of the single DOFs are not
    compared: those of a quasi-periodic or chaotic motion (bogies hunting unlocked) change from record to record,
    and so do its returns to the section, which give it no frequency."""
    if _pattern(a, wheelsets) != _pattern(b, wheelsets):
        return False
    if abs(a.size - b.size) > size_tol * max(a.size, b.size):
        return False
    if a.motion == "periodic" and b.motion == "periodic":
        fa, fb = a.frequency, b.frequency
        if np.isfinite(fa) and np.isfinite(fb) and abs(fa - fb) > 0.1 * max(fa, fb):
            return False
    return True


@dataclass
class _Record:
    """A member hunting at a grid speed: what the sweeps saw."""

    k: int  # grid index
    member: int  # member ident
    attractor: Attractor
    state: np.ndarray
    how: str  # fresh, down, up
    came_from: int | None = None  # the record it was carried from (index into the records)


class _Sweeps:
    """The looks of the diagram and what they found."""

    def __init__(self, model, speeds, settings, clearance, progress):
        self.model, self.speeds, self.settings = model, speeds, settings
        self.clearance, self.progress = clearance, progress
        self.wheelsets = tuple(wheelset_lateral(model))
        self.records: list[_Record] = []
        self.simulated = 0.0
        self.next_id = 0

    def _members(self, x_eq: np.ndarray) -> list[Member]:
        # the standard disturbances only: the random ones of the critical speed's ensemble are not needed
        # at every speed, where the sweeps carry the attractors found at the others
        s = EnsembleSettings(**{**self.settings.__dict__, "members": 2})
        out = start_members(self.model, x_eq, s)
        for m in out:
            m.ident = self.next_id
            self.next_id += 1
        return out

    def fresh(self, equilibria: list[np.ndarray]) -> dict[int, list[tuple[Member, int]]]:
        """The standard disturbances at every grid speed, in one ensemble; the hunting ones by grid index."""
        members, where = [], []
        for k, x_eq in enumerate(equilibria):
            for m in self._members(x_eq):
                members.append(m)
                where.append(k)
        _log(self.progress, f"  fresh looks: {len(members)} disturbances at {len(self.speeds)} speeds")
        verdicts, states, kept, sim = run_members(
            self.model, [float(self.speeds[k]) for k in where], members, self.settings,
            flange_clearance=self.clearance,
        )
        self.simulated += sim
        found: dict[int, list[tuple[Member, int]]] = {}
        for m, k, a, x, keep in zip(members, where, verdicts, states, kept):
            if keep:
                m.state, m.speed, m.reference, m.attractor = x, float(self.speeds[k]), a.size, a
                self.records.append(_Record(k, m.ident, a, x, "fresh"))
                found.setdefault(k, []).append((m, len(self.records) - 1))
        return found

    def sweep(self, order: list[int], fresh: dict[int, list[tuple[Member, int]]], how: str) -> None:
        """Carry the hunting members along the grid in ``order``; the fresh hunters of each speed join."""
        alive: list[tuple[Member, int]] = []
        for step, k in enumerate(order):
            if step > 0 and alive:
                members = [m for m, _ in alive]
                verdicts, states, kept, sim = run_members(
                    self.model, [float(self.speeds[k])] * len(members), members, self.settings,
                    flange_clearance=self.clearance,
                )
                self.simulated += sim
                carried = []
                for (m, parent), a, x, keep in zip(alive, verdicts, states, kept):
                    if keep:
                        m.state, m.speed, m.reference, m.attractor = x, float(self.speeds[k]), a.size, a
                        self.records.append(_Record(k, m.ident, a, x, how, parent))
                        carried.append((m, len(self.records) - 1))
                n_run = len(members)
                _log(self.progress, f"  {how} {kmh(self.speeds[k]):7.1f} km/h: {len(carried)} of {n_run} kept")
                alive = carried
            # fresh hunters of this speed join, unless an attractor alike is carried already
            for m, rec in fresh.get(k, []):
                a = self.records[rec].attractor
                if not any(_alike(a, self.records[r].attractor, self.wheelsets) for _, r in alive):
                    clone = Member(self.next_id, m.origin, 0, -1, m.state.copy(), m.speed, m.section, m.section_value,
                                   m.frequency, reference=m.reference, attractor=m.attractor)
                    self.next_id += 1
                    alive.append((clone, rec))

    def branches(self) -> list[list[int]]:
        """The records grouped into branches (union of carried-from links and alike attractors at one speed
        or at neighbouring speeds)."""
        n = len(self.records)
        parent = list(range(n))

        def find(i: int) -> int:
            while parent[i] != i:
                parent[i] = parent[parent[i]]
                i = parent[i]
            return i

        def union(i: int, j: int) -> None:
            parent[find(i)] = find(j)

        for i, r in enumerate(self.records):
            carried = r.came_from is not None
            if carried and _alike(r.attractor, self.records[r.came_from].attractor, self.wheelsets, 0.5):
                union(i, r.came_from)
        by_k: dict[int, list[int]] = {}
        for i, r in enumerate(self.records):
            by_k.setdefault(r.k, []).append(i)
        for idx in by_k.values():
            for a in idx:
                for b in idx:
                    if a < b and _alike(self.records[a].attractor, self.records[b].attractor, self.wheelsets):
                        union(a, b)
        groups: dict[int, list[int]] = {}
        for i in range(n):
            groups.setdefault(find(i), []).append(i)
        return sorted(groups.values(), key=lambda g: -max(self.records[i].attractor.size for i in g))


def bifurcation_diagram(
    model,
    speeds,
    *,
    shooting_branch: bool = True,
    refine_folds: bool = True,
    settings: EnsembleSettings | None = None,
    progress: bool = False,
):
    """Fig. 8 over the whole range: every hunting branch found on the grid ``speeds`` [m/s], its fold refined,
    and each periodic branch continued by shooting (see the module docstring).

    Parameters
    ----------
    model : VehicleModel
        The vehicle (unchanged: the speed is each member's own parameter and
        the shooting continuation passes it with each call).
    speeds : sequence of float
        The grid [m/s].
    shooting_branch : bool
        Continue each periodic branch by shooting (stable and unstable parts).
    refine_folds : bool
        Bisect the lower end of each branch that ends inside the range.
    settings : EnsembleSettings, optional
    progress : bool
        Lines on stderr (km/h).
    """
    from railsim.model.state_roles import state_roles
    from railsim.stability.critical import (
        CriticalSpeedResult,
        CycleSample,
        HuntingBranch,
        shooting,
    )
    from railsim.stability.hunting import EnsembleSettings as _Settings
    from railsim.stability.hunting import follow_hunting
    from railsim.stability.linear import eigen_sweep
    from railsim.stability.report import linear_stability

    settings = settings or _Settings()
    speeds = np.unique(np.asarray(speeds, dtype=float))
    if speeds.size < 2:
        raise InputError("bifurcation_diagram: need at least two speeds")
    notes: list[str] = []
    _log(progress, "the equilibrium on the grid and the linear critical speed ...")
    sweep = eigen_sweep(model, "V", speeds)
    eq_stable = np.array([p.eigenvalues.real.max() < 0 for p in sweep.points])
    equilibria = [p.x_eq for p in sweep.points]
    if len(sweep.points) < speeds.size:
        eq_stable = np.concatenate([eq_stable, np.zeros(speeds.size - eq_stable.size, dtype=bool)])
        notes.append(sweep.note + "; the speeds above are looked at from the sweeps only")
    report = None
    try:
        report = linear_stability(model, first_crossing_only=True)
    except ValueError as exc:
        notes.append(f"linear critical speed: {exc}")
    v_lin = report.critical.speed if report is not None and report.critical else None
    clearance = flange_clearance(model)
    sw = _Sweeps(model, speeds, settings, clearance, progress)
    fresh = sw.fresh(equilibria)
    n = speeds.size
    sw.sweep(list(range(n - 1, -1, -1)), fresh, "down")
    sw.sweep(list(range(n)), fresh, "up")
    roles = state_roles(model)
    out_branches: list[AttractorBranch] = []
    for group in sw.branches():
        by_k: dict[int, list[int]] = {}
        for i in group:
            by_k.setdefault(sw.records[i].k, []).append(i)
        points = []
        for k in sorted(by_k):
            recs = [sw.records[i] for i in by_k[k]]
            best = max(recs, key=lambda r: r.attractor.size)
            points.append(BranchPoint(float(speeds[k]), best.attractor, best.state, {r.how for r in recs}))
        top = max(points, key=lambda p: p.attractor.size)
        name = branch_name(model, top.attractor, top.speed)
        out_branches.append(AttractorBranch(name, points, end_above=min(by_k) > 0 and max(by_k) < n - 1))
    # the same attractor found as two branches (e.g. by a sweep each): merged when alike wherever both exist
    out_branches = _merged(out_branches, sw.wheelsets)
    for br in out_branches:
        lowest_k = int(np.searchsorted(speeds, br.points[0].speed))
        if lowest_k > 0 and refine_folds:
            _refine(model, br, float(speeds[lowest_k - 1]), settings, clearance, progress, follow_hunting)
        elif lowest_k > 0:
            br.fold_bracket = (float(speeds[lowest_k - 1]), br.points[0].speed)
            br.fold = 0.5 * sum(br.fold_bracket)
        samples = [
            CycleSample(p.speed, dict(p.attractor.amplitudes), p.attractor.frequency, True, p.state, roles=roles)
            for p in br.points
        ]
        low = br.points[0]
        br.path = CriticalSpeedResult(
            "path", br.fold, low.attractor.frequency, dict(low.attractor.amplitudes), samples, br.fold_bracket,
            {"points": len(samples), "kinds": sorted({p.attractor.kind for p in br.points})},
        )
        if shooting_branch:
            br.shooting = _continue(model, br, speeds, shooting, notes, progress)
    if shooting_branch and v_lin is not None and speeds[0] <= v_lin <= speeds[-1]:
        _from_hopf(model, report, speeds, out_branches, notes, progress)
    if not out_branches:
        notes.append(
            f"no hunting anywhere in {kmh(speeds[0]):.0f}-{kmh(speeds[-1]):.0f} km/h: every disturbance of "
            "every speed decays, and no sweep carried a motion into the range"
        )
    triples = []
    for br in out_branches:
        if br.points:
            found = ", ".join(sorted(set().union(*(p.found_by for p in br.points))))
            triples.append((HuntingBranch(br.name, found, br.path.branch[-1]), br.path, br.shooting))
        else:  # orbits from the Hopf point alone
            triples.append((HuntingBranch(br.name, "the Hopf point", br.shooting.branch[0]), None, br.shooting))
    for br in out_branches:
        notes.extend(f"{br.name}: {t}" for t in br.notes)
    diagram = BifurcationDiagram(speeds, triples, out_branches, eq_stable, v_lin, report, notes, sw.simulated)
    from railsim.stability.critical import bifurcation_type

    diagram.bifurcation_type, note = bifurcation_type(diagram.critical_speed, report, settings.refine)
    if note:
        notes.append(note)
    return diagram


def _merged(branches: list[AttractorBranch], wheelsets: tuple[str, ...]) -> list[AttractorBranch]:
    """Branches that are the same attractor wherever both exist, as one."""
    out: list[AttractorBranch] = []
    for br in branches:
        for other in out:
            common = {p.speed for p in br.points} & {p.speed for p in other.points}
            alike = [
                _alike(next(p for p in br.points if p.speed == v).attractor,
                       next(p for p in other.points if p.speed == v).attractor, wheelsets)
                for v in common
            ]
            if common and 2 * sum(alike) > len(alike):  # alike at most of the speeds both are found at
                mine = {p.speed: p for p in other.points}
                for p in br.points:
                    if p.speed in mine:
                        mine[p.speed].found_by |= p.found_by
                    else:
                        mine[p.speed] = p
                other.points = [mine[v] for v in sorted(mine)]
                break
        else:
            out.append(br)
    return out


def _refine(model, br: AttractorBranch, below: float, settings, clearance, progress, follow_hunting) -> None:
    """Bisect the lower end of ``br`` between ``below`` [m/s] and its lowest point on an ensemble of members
    started from that point and seeded perturbations of it (the bisection of
    :func:`railsim.stability.hunting.follow_hunting`)."""
    from railsim.model.state_roles import wheelset_lateral
    from railsim.stability.hunting import perturbed_member, state_scale

    low = br.points[0]
    section = max(wheelset_lateral(model), key=lambda s: low.attractor.amplitudes.get(s, 0.0))
    first = Member(0, f"the branch at {kmh(low.speed):.1f} km/h", 0, 0, low.state.copy(), low.speed, section,
                   float(low.state[model.state_index(section)]), low.attractor.frequency, hunted=[low.speed],
                   reference=low.attractor.size, attractor=low.attractor)
    rng = np.random.default_rng(settings.seed + 3)
    scale = state_scale(model, [low.state])
    members = [first] + [
        perturbed_member(model, first, k, rng, settings, scale, low.speed) for k in range(1, settings.members)
    ]
    for k, m in enumerate(members):
        m.group, m.attractor = k % 2, low.attractor
    _log(progress, f"  {br.name}: its lower end between {kmh(below):.1f} and {kmh(low.speed):.1f} km/h ...")
    ens = follow_hunting(model, low.speed, below - 1e-9, low.speed - below, members=members, settings=settings,
                         flange_clearance=clearance)
    br.ensemble = ens
    if ens.bracket is not None:
        br.fold_bracket, br.fold = ens.bracket, ens.speed
    else:
        br.notes.append(f"the lower end was not bracketed: a member still hunts at {kmh(below):.1f} km/h")


def _from_hopf(model, report, speeds, branches: list[AttractorBranch], notes: list[str], progress: bool) -> None:
    """The orbits born at the Hopf point (the linear critical speed in the range), continued by shooting; given to
    the simulated branch whose fold they reach (the unstable branch between the Hopf point and the fold of a
    subcritical one), or kept as a branch of their own."""
    from railsim.stability.critical import hopf_branch

    v_lin = report.critical.speed
    _log(progress, f"  shooting from the Hopf point at {kmh(v_lin):.1f} km/h ...")
    try:
        res = hopf_branch(model, report, float(speeds[0]), v_other=float(speeds[-1]), progress=progress)
    except Exception as exc:  # noqa: BLE001 - the simulated branches are still worth showing
        notes.append(f"shooting from the Hopf point at {kmh(v_lin):.1f} km/h: {type(exc).__name__}: {exc}")
        return
    branch = res.details["branch"]
    reached = float(np.min(branch.param))
    if res.speed is None and branch.status == "step-size" and _at_a_turn(branch.param):
        # the corrector failed where the speed had stopped moving: at the fold (where a torus bifurcation of
        # the orbits, the quasi-periodic motion beside it, defeats Newton's method); the speed reached is the fold
        res.speed = float(branch.param[-1])
        res.details["fold_estimate"] = "the speed where the continuation stalled at the turning point"
    how = f"from the Hopf point at {kmh(v_lin):.1f} km/h, {len(branch)} orbits"
    if res.speed is not None:
        how += f", fold {kmh(res.speed):.2f} km/h"
    else:
        how += f" down to {kmh(reached):.2f} km/h ({branch.message})"
    end = res.speed if res.speed is not None else reached
    near = [b for b in branches if b.fold is not None and abs(b.fold / end - 1) < 0.02]
    if near:
        b = min(near, key=lambda b: abs(b.fold - end))
        if b.shooting is None or b.shooting.speed is None:
            b.shooting = res
        else:
            b.hopf = res
        b.notes.append(
            f"the periodic orbits {how}: they meet the simulated fold at {kmh(b.fold):.2f} km/h "
            f"({100 * (end / b.fold - 1):+.2f} %)"
        )
        return
    notes.append(f"the periodic orbits {how}: no simulated branch ends there")
    branches.append(AttractorBranch(f"orbits from the Hopf point at {kmh(v_lin):.1f} km/h", [], shooting=res))


def _at_a_turn(param: np.ndarray) -> bool:
    """Whether the parameter came to rest along the last orbits of a branch (steps shrinking to below 1e-4 of
    its span): the continuation reached a turning point."""
    if param.size < 4:
        return False
    steps = np.abs(np.diff(param[-4:]))
    span = float(np.ptp(param)) or 1.0
    return bool(steps[-1] < 1e-4 * span and steps[-1] <= steps[0])


def _continue(model, br: AttractorBranch, speeds, shooting, notes: list[str], progress: bool):
    """Shooting from the branch's lowest periodic point, through its fold and on (stable and unstable)."""
    periodic = [p for p in br.points if p.attractor.motion == "periodic"]
    if not periodic:
        kinds = ", ".join(sorted({p.attractor.kind for p in br.points}))
        br.notes.append(f"no shooting: the branch is not periodic anywhere on the grid ({kinds}): no periodic "
                        "orbit to continue")
        return None
    start = periodic[0]
    _log(progress, f"  {br.name}: shooting from {kmh(start.speed):.1f} km/h ...")
    try:
        res = shooting(model, start.state, start.speed, float(speeds[0]), period=1.0 / start.attractor.frequency,
                       max_folds=None, max_points=80, progress=progress, segments=4,
                       bounds=(float(speeds[0]), float(speeds[-1])))
    except Exception as exc:  # noqa: BLE001 - the simulated branch is still worth showing
        br.notes.append(f"shooting from {kmh(start.speed):.1f} km/h: {type(exc).__name__}: {exc}")
        return None
    branch = res.details.get("branch")
    if res.speed is None:
        why = branch.message if branch is not None else "no fold"
        br.notes.append(f"shooting from {kmh(start.speed):.1f} km/h found no fold: {why}")
    elif br.fold is not None:
        rel = res.speed / br.fold - 1.0
        br.notes.append(
            f"fold by shooting {kmh(res.speed):.2f} km/h, by simulation {kmh(br.fold):.2f} km/h "
            f"({100 * rel:+.2f} %); the continuation ended: {branch.message if branch is not None else ''}"
        )
    return res
