"""Vibration forms of harmonic components (paper, Sect. 3.3, Figs. 16–20).

In: a response (a :class:`railsim.running.simulate.SimulationResult`, or sample
times and a state array) and a frequency [Hz].
Out: :class:`VibrationForm` — the amplitude A_i and phase α_i of every DOF's
component ``A_i cos(2π f t + α_i)`` at that frequency, i.e. the vector
``A_i e^{iα_i}`` of the paper's vector diagrams (Fig. 16b) — its
normalisation (Figs. 18 and 20), the comparison of two forms DOF by DOF
(:func:`compare_forms`, :func:`format_comparison`), the modal assurance
criterion (:func:`modal_assurance`), and the paper's three forms of the
550 km/h case (:func:`steady_unsteady_forms`): the hunting component at f_s
under steady loads, and the self-excited (f_u) and forced (f_a) components
under unsteady loads.

Estimator. One frequency is used for all DOFs, so that their relative
phases do not depend on the time origin: it is refined at most once, on a
reference DOF (:func:`railsim.analysis.combinations.peak_frequency`, the
amplitude maximised below the FFT bin), and then every DOF's coefficient is
the Hann-weighted discrete-time Fourier transform at that frequency (mean
removed), ``A e^{iα} = Σ w_k x_k e^{−2πi f t_k} / (½ Σ w_k)`` — the quantity
:func:`peak_frequency` maximises, so the reference DOF gets exactly the
amplitude and phase it reports. Its side lobes fall as 1/d³ (d in FFT
bins), so a component d bins away leaks about A_other / (π d (d² − 1)).
``method="lstsq"`` instead fits the component by linear least squares
(:func:`railsim.analysis.signals.harmonics`), jointly with the components
named in ``also``; it is exact for the listed components but leaks like a
rectangular window (about A_other / (π d)) for unlisted ones.

Phases are those of :func:`railsim.analysis.signals.harmonics`: α in
``A cos(2π f t + α)``, referred to t = 0, in (−π, π]. Only phase
*differences* within one form are physical when forms come from different
runs or frequencies; :func:`compare_forms` therefore compares phases
relative to a reference DOF of each form.

DOFs. Which DOFs are translations [m] and which rotations [rad], and the
paper's numbering of the 17 DOFs (:func:`railsim.model.state_roles.vehicle_dofs`),
come from the model's state roles (:mod:`railsim.model.state_roles`), carried by
every form (``units``, ``numbers``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from numbers import Integral, Real

import numpy as np

from railsim.analysis.combinations import combination_peaks, peak_frequency
from railsim.analysis.signals import hann_coefficients, harmonics, spectrum
from railsim.errors import InputError, UnknownNameError
from railsim.model.state_roles import StateRoles, is_rotation, state_roles, vehicle_dofs

#: SI units of the DOFs of a vibration form: translations and rotations.
FORM_UNITS = ("m", "rad")


def wrap_phase(angle):
    """Angle(s) [rad] wrapped to (−π, π]."""
    return np.pi - np.mod(np.pi - np.asarray(angle, dtype=float), 2 * np.pi)


def wrap_degrees(angle):
    """Angle(s) [deg] wrapped to (−180°, 180°] (so 170° − (−170°) gives −20°, not 340°)."""
    return 180.0 - np.mod(180.0 - np.asarray(angle, dtype=float), 360.0)


@dataclass(frozen=True, eq=False)
class VibrationForm:
    """The harmonic component of several DOFs at one frequency: ``x_i ≈ A_i cos(2π f t + α_i)``.

    Attributes
    ----------
    names : tuple of str
        The DOFs (state names).
    frequency : float
        The frequency f [Hz].
    amplitude : numpy.ndarray
        A_i ≥ 0: [m] for translations, [rad] for rotations; dimensionless
        for a normalised form.
    phase : numpy.ndarray
        α_i [rad] in (−π, π]: referred to t = 0, or to the reference phase
        for a normalised form.
    label : str
        A name for tables and legends, e.g. "steady f_s".
    normalisation : dict or None
        None for a form as measured; for a :meth:`normalised` one, the
        references used: ``{"translation": (dof or None, A_ref [m]),
        "rotation": (dof or None, A_ref [rad]), "phase": (dof or None, α_ref [rad])}``.
    units : tuple of str
        SI unit of each DOF, ``m`` (a translation) or ``rad`` (a rotation),
        from the model's state roles (keyword only, required).
    numbers : tuple of int or None
        The paper's number of each DOF (:func:`railsim.model.state_roles.vehicle_dofs`),
        None for a DOF outside them; all None when not given.
    """

    names: tuple[str, ...]
    frequency: float
    amplitude: np.ndarray
    phase: np.ndarray
    label: str = ""
    normalisation: dict | None = field(default=None)
    units: tuple[str, ...] = field(default=(), kw_only=True)
    numbers: tuple[int | None, ...] = field(default=(), kw_only=True)

    def __post_init__(self):
        object.__setattr__(self, "names", tuple(self.names))
        amp = np.asarray(self.amplitude, dtype=float).reshape(-1)
        ph = wrap_phase(np.asarray(self.phase, dtype=float).reshape(-1))
        if amp.size != len(self.names) or ph.size != len(self.names):
            raise InputError("names, amplitude and phase must have the same length")
        units = tuple(str(u) for u in self.units)
        if len(units) != len(self.names):
            raise InputError("names and units must have the same length")
        odd = [f"{n} [{u}]" for n, u in zip(self.names, units) if u not in FORM_UNITS]
        if odd:
            raise InputError(f"cannot tell whether {', '.join(odd)} are translations [m] or rotations [rad]")
        numbers = tuple(self.numbers) or (None,) * len(self.names)
        if len(numbers) != len(self.names):
            raise InputError("names and numbers must have the same length")
        object.__setattr__(self, "amplitude", amp)
        object.__setattr__(self, "phase", ph)
        object.__setattr__(self, "units", units)
        object.__setattr__(self, "numbers", numbers)

    # -- access --------------------------------------------------------------
    @property
    def rotation(self) -> np.ndarray:
        """Boolean mask of the rotational DOFs (unit rad)."""
        return np.array([is_rotation(u) for u in self.units], dtype=bool)

    @property
    def complex(self) -> np.ndarray:
        """The vectors A_i e^{iα_i} of the vector diagrams (Figs. 16b, 17, 19)."""
        return self.amplitude * np.exp(1j * self.phase)

    @property
    def phase_deg(self) -> np.ndarray:
        """α_i [deg] in (−180°, 180°]."""
        return wrap_degrees(np.degrees(self.phase))

    def index(self, dof: str | int) -> int:
        """Position of a DOF given by name or by the paper's number (1–17, see ``numbers``)."""
        if isinstance(dof, Integral) and not isinstance(dof, bool):
            if dof not in self.numbers:
                raise UnknownNameError(f"no DOF number {dof} in this form")
            return self.numbers.index(dof)
        try:
            return self.names.index(dof)
        except ValueError:
            raise UnknownNameError(f"no DOF {dof!r} in this form") from None

    def amplitude_of(self, dof: str | int) -> float:
        """A of one DOF (name or paper number)."""
        return float(self.amplitude[self.index(dof)])

    def phase_of(self, dof: str | int) -> float:
        """α of one DOF (name or paper number) [rad]."""
        return float(self.phase[self.index(dof)])

    def largest(self, rotation: bool) -> str | None:
        """The DOF with the largest amplitude among the rotations (True) or translations (False); None if none."""
        mask = self.rotation == rotation
        if not mask.any():
            return None
        k = np.flatnonzero(mask)[np.argmax(self.amplitude[mask])]
        return self.names[k]

    # -- normalisation -------------------------------------------------------
    def normalised(
        self,
        reference_translation: str | int | float | None = None,
        reference_rotation: str | int | float | None = None,
        reference_phase: str | int | float | None = None,
    ) -> VibrationForm:
        """The form with translations divided by A_ref_trans, rotations by A_ref_rot, phases relative to α_ref.

        Each reference is a DOF of this form (name, or the paper's number as
        an ``int``) or a value (``float``: an amplitude [m] / [rad] or a
        phase [rad], e.g. taken from another form as in the paper's Figs. 17
        and 19, where the steady form's y_w1 and ψ_w1 amplitudes scale both
        forms). The defaults are the paper's Figs. 18 and 20: each group by
        its largest amplitude (A_5 and A_9 for the hunting forms, A_4 and
        A_16 for the forced one) and phases relative to the reference
        translation DOF (α_5, resp. α_4); with a ``float``
        ``reference_translation`` the default phase reference is the largest
        translation.

        Returns
        -------
        VibrationForm
            Dimensionless amplitudes, phases α_i − α_ref [rad] wrapped to
            (−π, π] (``phase_deg``: (−180°, 180°]), the references in
            ``normalisation``.

        Raises
        ------
        ValueError
            If the form is already normalised or a reference amplitude is not > 0.
        """
        if self.normalisation is not None:
            raise InputError("the form is already normalised")
        refs = {}
        for group, ref, rot in (("translation", reference_translation, False), ("rotation", reference_rotation, True)):
            if not (self.rotation == rot).any():
                refs[group] = (None, float("nan"))
                continue
            dof, value = self._reference(ref, self.largest(rot), self.amplitude_of)
            if not value > 0:
                raise InputError(f"reference {group} amplitude must be > 0, got {value!r}")
            refs[group] = (dof, value)
        if reference_phase is None and refs["translation"][0] is None:
            reference_phase = self.largest(False) or self.largest(True)
        if reference_phase is None:
            reference_phase = refs["translation"][0]
        refs["phase"] = self._reference(reference_phase, None, self.phase_of)
        scale = np.where(self.rotation, refs["rotation"][1], refs["translation"][1])
        return VibrationForm(
            names=self.names,
            frequency=self.frequency,
            amplitude=self.amplitude / scale,
            phase=wrap_phase(self.phase - refs["phase"][1]),
            label=self.label,
            normalisation=refs,
            units=self.units,
            numbers=self.numbers,
        )

    def _reference(self, ref, default, getter) -> tuple[str | None, float]:
        if ref is None:
            ref = default
        if isinstance(ref, str) or (isinstance(ref, Integral) and not isinstance(ref, bool)):
            return self.names[self.index(ref)], getter(ref)
        if isinstance(ref, Real):
            return None, float(ref)
        raise TypeError(f"a reference is a DOF name, a DOF number (int) or a value (float), not {ref!r}")

    def as_dict(self) -> dict:
        """Plain values: label, frequency [Hz], and per DOF its number, amplitude and phase [deg]."""
        return {
            "label": self.label,
            "frequency_hz": float(self.frequency),
            "normalised": self.normalisation is not None,
            "dofs": [
                {"name": n, "number": k, "amplitude": float(a), "phase_deg": float(p)}
                for n, k, a, p in zip(self.names, self.numbers, self.amplitude, self.phase_deg)
            ],
        }


def vibration_form(
    t,
    X_or_result,
    names=None,
    frequency: float | None = None,
    *,
    refine_on: str | None = None,
    width: float | None = None,
    window: float | None = None,
    method: str = "hann",
    also=(),
    label: str = "",
    states=None,
    units=None,
) -> VibrationForm:
    """Amplitude and phase of each DOF's harmonic component at one frequency.

    Parameters
    ----------
    t : array_like or None
        Uniform sample times [s]; None to take those of a result.
    X_or_result : SimulationResult or array_like
        A result (its states named ``names`` are used), or samples of shape
        (n_samples, len(names)) whose columns are ``names``.
    names : sequence of str, optional
        The DOFs; the paper's 17 (:func:`railsim.model.state_roles.vehicle_dofs`) by default.
    frequency : float
        The frequency [Hz], in (0, Nyquist]. With ``refine_on`` an
        approximation, refined below the FFT bin.
    refine_on : str, optional
        A DOF on which the frequency is refined once
        (:func:`~railsim.analysis.combinations.peak_frequency` with
        ``width``), before all DOFs are evaluated at the refined frequency.
        None: ``frequency`` is used as given (e.g. the forcing frequency f_a,
        known exactly).
    width : float, optional
        Search half-width for the refinement [Hz]; one FFT bin by default.
    window : float, optional
        Use only the final ``window`` seconds (the settled response).
    method : {"hann", "lstsq"}
        The Hann-weighted transform (default; the estimator of
        ``peak_frequency``), or least squares (:func:`harmonics`) fitted
        jointly with the frequencies ``also`` (see the module notes).
    also : sequence of float
        Further frequencies [Hz] fitted with ``method="lstsq"``.
    label : str
        Stored on the form.
    states : model, result or StateRoles, optional
        Whose states ``names`` are (their units and the paper's numbering,
        :func:`railsim.model.state_roles.state_roles`); by default the result's.
    units : sequence of str, optional
        For array samples without ``states``: the SI unit of each column,
        ``m`` or ``rad`` (the form then has no paper numbers).

    Returns
    -------
    VibrationForm
        Amplitudes [m] / [rad] and phases [rad], referred to t = 0.

    Raises
    ------
    ValueError
        If the sampling is not uniform, the shapes disagree, the frequency
        is out of range, or array samples come with neither names nor states.
    """
    if states is None and not _is_result(X_or_result):
        if names is None or units is None:
            raise InputError("array samples need names= (their columns) and units= (m or rad each), or states=")
        names = tuple([names] if isinstance(names, str) else names)
        roles = StateRoles.plain(names, [units] if isinstance(units, str) else units)
        numbering: tuple[str, ...] = ()  # samples of no model cannot say the paper's numbers
    else:
        roles = state_roles(X_or_result if states is None else states)
        numbering = vehicle_dofs(roles)
    names = tuple(numbering if names is None else ([names] if isinstance(names, str) else names))
    if frequency is None:
        raise InputError("frequency [Hz] is required")
    t, X = _samples(t, X_or_result, names, window)
    f = float(frequency)
    if refine_on is not None:
        if refine_on not in names:
            raise InputError(f"refine_on {refine_on!r} is not one of names")
        f, _, _ = peak_frequency(t, X[:, names.index(refine_on)], f, width=width)
    nyquist = 0.5 * (t.size - 1) / (t[-1] - t[0])
    if not 0.0 < f <= nyquist:
        raise InputError(f"frequency {f} Hz outside (0, {nyquist:g}] Hz")
    if method == "hann":
        c = hann_coefficients(t, X, f)
        amp, ph = np.abs(c), np.angle(c)
    elif method == "lstsq":
        freqs = [f, *[float(g) for g in also]]
        amp, ph = np.empty(len(names)), np.empty(len(names))
        for j in range(len(names)):
            a, p = harmonics(t, X[:, j], freqs)
            amp[j], ph[j] = a[0], p[0]
    else:
        raise InputError(f"method must be 'hann' or 'lstsq', not {method!r}")
    units = tuple(roles.unit(n) for n in names)
    numbers = tuple(numbering.index(n) + 1 if n in numbering else None for n in names)
    return VibrationForm(names=names, frequency=f, amplitude=amp, phase=ph, label=label, units=units, numbers=numbers)


def _is_result(data) -> bool:
    return hasattr(data, "state_names") and hasattr(data, "dof")


def _samples(t, data, names, window) -> tuple[np.ndarray, np.ndarray]:
    if _is_result(data):
        tt = np.asarray(data.t if t is None else t, dtype=float)
        X = np.column_stack([data.dof(n) for n in names])
    else:
        if t is None:
            raise InputError("t is required with an array of samples")
        tt = np.asarray(t, dtype=float)
        X = np.asarray(data, dtype=float)
        if X.ndim == 1:
            X = X[:, None]
        if X.shape[1] != len(names):
            raise InputError(f"the samples have {X.shape[1]} columns for {len(names)} names")
    if tt.ndim != 1 or X.shape[0] != tt.size:
        raise InputError("t and the samples must have the same number of rows")
    if window is not None:
        sel = tt >= tt[-1] - float(window)
        tt, X = tt[sel], X[sel]
    if tt.size < 8:
        raise InputError("need at least 8 samples")
    dt = (tt[-1] - tt[0]) / (tt.size - 1)
    if not dt > 0 or np.max(np.abs(np.diff(tt) - dt)) > 1e-6 * dt:
        raise InputError("t must be uniformly sampled and increasing; resample first")
    return tt, X


def modal_assurance(a: VibrationForm, b: VibrationForm, group: str | None = None) -> float:
    """Modal assurance criterion |aᴴb|² / (|a|² |b|²) of the complex vectors A e^{iα} of two forms.

    1 when the forms are proportional (any common scale and phase shift), 0
    when orthogonal. Translations [m] and rotations [rad] differ in scale, so
    compare them separately.

    Parameters
    ----------
    a, b : VibrationForm
        Forms over the same DOFs (matched by name; normalised or not).
    group : {None, "translation", "rotation"}
        The DOFs compared: all of a's (None), or one group.

    Returns
    -------
    float
        In [0, 1]; NaN if either vector is zero.
    """
    names = [n for n, rot in zip(a.names, a.rotation) if group is None or rot == (group == "rotation")]
    if group not in (None, "translation", "rotation"):
        raise InputError("group must be None, 'translation' or 'rotation'")
    if not names:
        raise InputError(f"no {group} DOFs in the form")
    va = np.array([a.complex[a.index(n)] for n in names])
    vb = np.array([b.complex[b.index(n)] for n in names])
    den = np.vdot(va, va).real * np.vdot(vb, vb).real
    return float(abs(np.vdot(va, vb)) ** 2 / den) if den > 0 else float("nan")


@dataclass(frozen=True)
class FormComparisonRow:
    """One DOF of two vibration forms a and b (paper, Figs. 17–20).

    Attributes
    ----------
    number : int or None
        The paper's DOF number.
    name : str
        The DOF.
    rotation : bool
        True for an angle.
    amplitude_a, amplitude_b : float
        A [m] or [rad].
    ratio : float
        amplitude_b / amplitude_a.
    change_pct : float
        100 (ratio − 1) [%], e.g. +159 %.
    phase_a_deg, phase_b_deg : float
        α − α_ref of each form [deg] in (−180°, 180°], α_ref the phase of the
        comparison's reference DOF in that form (Figs. 17 and 19).
    phase_difference_deg : float
        phase_b_deg − phase_a_deg wrapped to (−180°, 180°].
    normalised_a, normalised_b : float
        Amplitudes of each form normalised by its own largest of the DOF's
        group (Figs. 18 and 20).
    normalised_ratio, normalised_change_pct : float
        normalised_b / normalised_a and 100 (that − 1) [%].
    normalised_phase_a_deg, normalised_phase_b_deg : float
        Phases relative to each form's largest translation [deg] (α_i − α_5 for
        hunting, α_i − α_4 for the forced form in the paper).
    normalised_phase_difference_deg : float
        Their difference wrapped to (−180°, 180°] (the paper's 173.27° for the
        rear-frame roll, f_a against f_u).
    """

    number: int | None
    name: str
    rotation: bool
    amplitude_a: float
    amplitude_b: float
    ratio: float
    change_pct: float
    phase_a_deg: float
    phase_b_deg: float
    phase_difference_deg: float
    normalised_a: float
    normalised_b: float
    normalised_ratio: float
    normalised_change_pct: float
    normalised_phase_a_deg: float
    normalised_phase_b_deg: float
    normalised_phase_difference_deg: float


class FormComparison(list):
    """The rows of :func:`compare_forms` (one :class:`FormComparisonRow` per DOF, in a's order).

    Attributes
    ----------
    label_a, label_b : str
        The forms' labels.
    frequency_a, frequency_b : float
        Their frequencies [Hz].
    reference : str
        The DOF whose phase is the zero of ``phase_*_deg`` in both forms.
    mac_translation, mac_rotation : float
        :func:`modal_assurance` over the translations and over the rotations
        (NaN when the group is absent).
    """

    def __init__(self, rows, *, label_a, label_b, frequency_a, frequency_b, reference, mac_translation, mac_rotation):
        super().__init__(rows)
        self.label_a = label_a
        self.label_b = label_b
        self.frequency_a = frequency_a
        self.frequency_b = frequency_b
        self.reference = reference
        self.mac_translation = mac_translation
        self.mac_rotation = mac_rotation

    def extreme(self, attribute: str) -> FormComparisonRow:
        """The row with the largest |attribute|, e.g. ``"change_pct"`` or ``"phase_difference_deg"``."""
        finite = [r for r in self if np.isfinite(getattr(r, attribute))]
        return max(finite or self, key=lambda r: abs(getattr(r, attribute)))


def compare_forms(a: VibrationForm, b: VibrationForm, *, reference: str | int = "y_w1") -> FormComparison:
    """Compare two vibration forms DOF by DOF: amplitude ratios and phase differences.

    Raw comparison (Figs. 17 and 19): amplitude ratio b/a and change in %,
    and the difference of the phases relative to ``reference`` in each form
    (the forms may come from different runs or frequencies, so only phases
    within a form are comparable). Normalised comparison (Figs. 18 and 20):
    each form by :meth:`VibrationForm.normalised` with its defaults (its own
    largest translation and rotation, phases relative to its largest
    translation).

    Parameters
    ----------
    a, b : VibrationForm
        Forms as measured (not normalised); b must contain a's DOFs.
    reference : str or int
        The phase-reference DOF of the raw comparison (name or paper number);
        the paper's y_w1 (DOF 1).

    Returns
    -------
    FormComparison
        One row per DOF of a, with the MACs of translations and rotations.
    """
    if a.normalisation is not None or b.normalisation is not None:
        raise InputError("compare forms as measured, not normalised ones")
    ref = a.names[a.index(reference)]
    na, nb = a.normalised(), b.normalised()
    ra, rb = a.phase_of(ref), b.phase_of(ref)
    rows = []
    with np.errstate(divide="ignore", invalid="ignore"):
        for i, name in enumerate(a.names):
            j = b.index(name)
            ratio = float(np.float64(b.amplitude[j]) / a.amplitude[i])
            n_ratio = float(np.float64(nb.amplitude[j]) / na.amplitude[i])
            pa = float(wrap_degrees(np.degrees(a.phase[i] - ra)))
            pb = float(wrap_degrees(np.degrees(b.phase[j] - rb)))
            npa, npb = float(na.phase_deg[i]), float(nb.phase_deg[j])
            rows.append(
                FormComparisonRow(
                    number=a.numbers[i],
                    name=name,
                    rotation=bool(a.rotation[i]),
                    amplitude_a=float(a.amplitude[i]),
                    amplitude_b=float(b.amplitude[j]),
                    ratio=ratio,
                    change_pct=100.0 * (ratio - 1.0),
                    phase_a_deg=pa,
                    phase_b_deg=pb,
                    phase_difference_deg=float(wrap_degrees(pb - pa)),
                    normalised_a=float(na.amplitude[i]),
                    normalised_b=float(nb.amplitude[j]),
                    normalised_ratio=n_ratio,
                    normalised_change_pct=100.0 * (n_ratio - 1.0),
                    normalised_phase_a_deg=npa,
                    normalised_phase_b_deg=npb,
                    normalised_phase_difference_deg=float(wrap_degrees(npb - npa)),
                )
            )
    rot = a.rotation
    return FormComparison(
        rows,
        label_a=a.label or "a",
        label_b=b.label or "b",
        frequency_a=a.frequency,
        frequency_b=b.frequency,
        reference=ref,
        mac_translation=modal_assurance(a, b, "translation") if (~rot).any() else float("nan"),
        mac_rotation=modal_assurance(a, b, "rotation") if rot.any() else float("nan"),
    )


def format_comparison(rows: FormComparison) -> str:
    """A text table of :func:`compare_forms`: amplitudes in mm / mrad, ratios, changes [%], phases [deg].

    Columns: DOF number and name; A_a, A_b; b/a; change; Δα (phases
    relative to the reference DOF); then the normalised amplitudes of a and
    b and the difference of the normalised phases. A header gives the
    labels, frequencies and MACs, a footer the largest changes.
    """
    la = getattr(rows, "label_a", "a")
    lb = getattr(rows, "label_b", "b")
    lines = []
    if isinstance(rows, FormComparison):
        lines.append(
            f"a = {la} ({rows.frequency_a:.4f} Hz), b = {lb} ({rows.frequency_b:.4f} Hz); "
            f"phases relative to {rows.reference}; MAC translations {rows.mac_translation:.4f}, "
            f"rotations {rows.mac_rotation:.4f}"
        )
    head = (
        f"{'No':>3} {'DOF':<7} {'A_a':>9} {'A_b':>9} {'unit':<4} {'b/a':>8} {'change':>9} "
        f"{'α_a':>7} {'α_b':>7} {'Δα':>7} | {'Â_a':>6} {'Â_b':>6} {'Δα̂':>7}"
    )
    lines += [head, "-" * len(head)]
    for r in rows:
        unit = "mrad" if r.rotation else "mm"
        num = "" if r.number is None else str(r.number)
        lines.append(
            f"{num:>3} {r.name:<7} {1e3 * r.amplitude_a:>9.4f} {1e3 * r.amplitude_b:>9.4f} {unit:<4} "
            f"{r.ratio:>8.3f} {r.change_pct:>+8.1f}% {r.phase_a_deg:>7.1f} {r.phase_b_deg:>7.1f} "
            f"{r.phase_difference_deg:>+7.1f} | {r.normalised_a:>6.3f} {r.normalised_b:>6.3f} "
            f"{r.normalised_phase_difference_deg:>+7.1f}"
        )
    if isinstance(rows, FormComparison) and len(rows):
        c, p, q = (
            rows.extreme("change_pct"),
            rows.extreme("phase_difference_deg"),
            rows.extreme("normalised_phase_difference_deg"),
        )
        lines.append(
            f"largest change {c.change_pct:+.1f}% ({c.name}); largest phase difference "
            f"{p.phase_difference_deg:+.1f}° ({p.name}); of the normalised forms "
            f"{q.normalised_phase_difference_deg:+.1f}° ({q.name})"
        )
    return "\n".join(lines)


@dataclass(frozen=True, eq=False)
class SteadyUnsteadyForms:
    """The paper's three vibration forms of one speed (Sect. 3.3) and their comparisons.

    Attributes
    ----------
    f_s, f_u, f_a : float
        Hunting frequency under steady loads, self-excited frequency under
        unsteady loads, forcing frequency [Hz].
    steady : VibrationForm
        Steady loads at f_s.
    self_excited : VibrationForm
        Unsteady loads at f_u.
    forced : VibrationForm
        Unsteady loads at f_a.
    self_vs_steady : FormComparison
        a = steady (f_s), b = self-excited (f_u): Figs. 17 and 18.
    forced_vs_self : FormComparison
        a = self-excited (f_u), b = forced (f_a): Figs. 19 and 20.
    peaks : list of CombinationPeak
        The spectral peaks of the unsteady reference DOF (f_u found among them).
    """

    f_s: float
    f_u: float
    f_a: float
    steady: VibrationForm
    self_excited: VibrationForm
    forced: VibrationForm
    self_vs_steady: FormComparison
    forced_vs_self: FormComparison
    peaks: list

    @property
    def forms(self) -> dict[str, VibrationForm]:
        """The three forms by label (for the plots)."""
        return {f.label: f for f in (self.steady, self.self_excited, self.forced)}


def steady_unsteady_forms(
    steady_result,
    unsteady_result,
    *,
    f_a: float | None = None,
    window: float | None = None,
    names=None,
    reference: str = "y_w1",
    max_order: int = 4,
) -> SteadyUnsteadyForms:
    """The vibration forms at f_s (steady loads), f_u and f_a (unsteady loads), and their comparisons.

    f_s: the largest spectral peak of ``reference`` (y_w1, the paper's
    Fig. 11) under steady loads, refined with ``peak_frequency``. f_u: the
    largest peak of ``reference`` under unsteady loads that is not a multiple
    of f_a (``combination_peaks(...).f_self``), refined the same way. f_a is
    used as given (the forcing is exactly periodic). Each form is evaluated at
    its one frequency for all DOFs (see :func:`vibration_form`).

    Parameters
    ----------
    steady_result, unsteady_result : SimulationResult
        Runs at the same speed under steady and unsteady loads.
    f_a : float, optional
        Forcing frequency [Hz]; the unsteady result's parameter ``f_a`` by default.
    window : float, optional
        Final seconds of each run analysed (the settled response) [s]; all of it for None.
    names : sequence of str, optional
        The DOFs; the paper's 17 (:func:`railsim.model.state_roles.vehicle_dofs` of the steady result) by default.
    reference : str
        The DOF whose spectrum gives f_s and f_u, and the phase reference of the raw comparisons.
    max_order : int
        Largest |p|, |q| of the combination labels.

    Returns
    -------
    SteadyUnsteadyForms

    Raises
    ------
    ValueError
        If the unsteady response has no peak other than multiples of f_a.
    """
    if f_a is None:
        f_a = float(unsteady_result.params["f_a"])
    names = tuple(vehicle_dofs(steady_result) if names is None else names)
    ts, ys = _reference_samples(steady_result, reference, window)
    f, a = spectrum(ts, ys)
    k = 2 + int(np.argmax(a[2:]))  # the lowest bins hold the mean and drift
    f_s, _, _ = peak_frequency(ts, ys, float(f[k]))
    tu, yu = _reference_samples(unsteady_result, reference, window)
    peaks = combination_peaks(tu, yu, f_a, max_order=max_order)
    if peaks.f_self is None:
        raise InputError("the unsteady response has no self-excited component (every peak is a multiple of f_a)")
    f_u, _, _ = peak_frequency(tu, yu, peaks.f_self)
    steady = vibration_form(None, steady_result, names, f_s, window=window, label="steady f_s")
    self_excited = vibration_form(None, unsteady_result, names, f_u, window=window, label="unsteady f_u")
    forced = vibration_form(None, unsteady_result, names, f_a, window=window, label="unsteady f_a")
    return SteadyUnsteadyForms(
        f_s=float(f_s),
        f_u=float(f_u),
        f_a=float(f_a),
        steady=steady,
        self_excited=self_excited,
        forced=forced,
        self_vs_steady=compare_forms(steady, self_excited, reference=reference),
        forced_vs_self=compare_forms(self_excited, forced, reference=reference),
        peaks=list(peaks),
    )


def _reference_samples(result, name, window) -> tuple[np.ndarray, np.ndarray]:
    sel = result.window(window)
    return result.t[sel], result.dof(name)[sel]
