"""Figures of a track-irregularity record: each channel against distance, and its PSD beside the target.

In: a :class:`~railsim.track.record.TrackIrregularity` and, optionally, the
spectrum it should follow (a :class:`~railsim.track.spectra.TrackSpectrum` or
its name; by default the one a synthetic record names in its metadata).
Out: one PNG (or any suffix matplotlib writes), written atomically like every
figure of :mod:`railsim.plots.figures`: per channel, the irregularity [mm]
against distance [m] on the left and, on the right, the Welch estimate
(:meth:`~railsim.track.record.TrackIrregularity.psd`) with the target PSD on
log-log axes, m²/(rad/m) against Ω [rad/m], the band of a synthetic record
marked by its wavelengths.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from railsim.errors import InputError
from railsim.plots.figures import _figure_function, _pyplot, _save
from railsim.track.record import TrackIrregularity
from railsim.track.spectra import CHANNELS, TrackSpectrum, spectrum_by_name

__all__ = ["plot_track", "track_figure", "MAX_DRAWN_POINTS"]

#: Longest trace drawn against distance; longer records are drawn every k-th sample (the title says so).
MAX_DRAWN_POINTS = 20_000

_LABELS = {
    "alignment": "alignment (+ right)",
    "level": "level (+ up)",
    "cross_level": "cross level (+ left rail higher)",
    "gauge": "gauge (+ wider)",
}


def _target(track: TrackIrregularity, spectrum) -> TrackSpectrum | None:
    if spectrum is None:
        name = track.metadata.get("spectrum")
        if not name:
            return None
        try:
            return spectrum_by_name(name)
        except InputError:
            return None
    if isinstance(spectrum, str):
        return spectrum_by_name(spectrum)
    if isinstance(spectrum, TrackSpectrum):
        return spectrum
    raise InputError(f"spectrum {spectrum!r}: expected a TrackSpectrum, a spectrum name or None")


def plot_track(
    track: TrackIrregularity,
    path: str | Path,
    *,
    spectrum: TrackSpectrum | str | None = None,
    segment_m: float | None = None,
    title: str | None = None,
) -> Path:
    """Plot the four channels against distance and their Welch PSDs beside the target spectrum.

    Parameters
    ----------
    track : TrackIrregularity
        The record.
    path : str or Path
        The figure file (its suffix picks the format; PNG by default).
    spectrum : TrackSpectrum or str, optional
        The target drawn beside each PSD; by default the spectrum named in the
        record's metadata (synthetic records), else none.
    segment_m : float, optional
        Welch segment length [m] (default: :meth:`TrackIrregularity.segment_points`).
    title : str, optional
        Figure title; by default the record's description.

    Returns
    -------
    Path
        ``path``, written atomically.
    """
    return _save(track_figure(track, spectrum=spectrum, segment_m=segment_m, title=title), _pyplot(), path)


@_figure_function
def track_figure(
    track: TrackIrregularity,
    *,
    spectrum: TrackSpectrum | str | None = None,
    segment_m: float | None = None,
    title: str | None = None,
):
    """The figure of :func:`plot_track`: laid out, unsaved (its arguments but ``path``)."""
    if not isinstance(track, TrackIrregularity):
        raise InputError(f"plot_track: expected a TrackIrregularity, got {type(track).__name__}")
    target = _target(track, spectrum)
    plt = _pyplot()
    n = len(track)
    stride = max(1, math.ceil(n / MAX_DRAWN_POINTS))
    bands = track.metadata.get("band") or {}
    fig, axes = plt.subplots(len(CHANNELS), 2, figsize=(14, 2.9 * len(CHANNELS)), squeeze=False)
    for row, c in enumerate(CHANNELS):
        ax_s, ax_p = axes[row]
        ax_s.plot(track.s[::stride], 1e3 * track.channel(c)[::stride], lw=0.6, color="C0")
        ax_s.set(xlabel="distance s [m]", ylabel=f"{_LABELS[c]} [mm]")
        ax_s.grid(alpha=0.3)
        omega, psd = track.psd(c, segment_m=segment_m)
        ax_p.loglog(omega, psd, lw=0.8, color="C0", label="Welch estimate of the record")
        if target is not None:
            with np.errstate(all="ignore"):
                ref = np.asarray(target.psd(c, omega), dtype=float)
            ax_p.loglog(omega, ref, lw=1.4, ls="--", color="C3", label=f"target: {target.name}")
        positive = psd[psd > 0]
        if positive.size:
            ax_p.set_ylim(max(positive.min(), positive.max() * 1e-8) / 2, positive.max() * 5)
        if c in bands:
            for lam in bands[c]:
                ax_p.axvline(2.0 * math.pi / lam, color="0.5", lw=0.8, ls=":")
                ax_p.annotate(
                    f"λ = {lam:g} m", (2.0 * math.pi / lam, 1.0), xycoords=("data", "axes fraction"),
                    xytext=(2, -10), textcoords="offset points", fontsize=7, color="0.4",
                )
        ax_p.set(xlabel="Ω = 2π/λ [rad/m]", ylabel=f"PSD of {c} [m²/(rad/m)]")
        ax_p.grid(alpha=0.3)
        ax_p.legend(fontsize=8, loc="lower left")
    head = title or track.description or "track irregularities"
    if stride > 1:
        head += f" (every {stride}th sample drawn)"
    fig.suptitle(head)
    return fig
