"""Plots of a parameter study: box plots per level (the paper's Fig. 25) and the range analysis."""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from railsim.errors import InputError
from railsim.plots.figures import _pyplot, _save
from railsim.studies.analysis import (
    LEVEL_DIGITS,
    RESULT_DIGITS,
    FactorAnalysis,
    StudyAnalysis,
    level_label,
    level_scale,
    scaled_unit,
    sig,
)

__all__ = ["plot_box_plots", "plot_level_means"]


def plot_box_plots(
    analysis: StudyAnalysis,
    path: str | Path,
    *,
    factors: Sequence[str] | None = None,
    title: str = "",
) -> Path:
    """Box plots of the response per level, one panel per factor (the paper's Fig. 25).

    Each box shows the statistics of the response over the ok cases at that
    level of the factor, as the paper: the whiskers reach the minimum and
    maximum, the box spans the lower to the upper quartile, the line is the
    median (the mean is marked too). The x tick labels give the level number
    and the parameter value; levels without ok cases stay empty.

    Parameters
    ----------
    analysis : StudyAnalysis
        The analysed study.
    path : str or Path
        PNG (or any matplotlib format) to write.
    factors : sequence of str, optional
        Parameter names (or labels) of the factors to show, in panel order;
        default all, in a grid. The paper's Fig. 25 a, b are ``f_a`` and ``C_u/C_s``.
    title : str, optional
        Figure title.

    Returns
    -------
    Path
        ``path``.
    """
    plt = _pyplot()
    fas = _select(analysis, factors)
    fig, axes = _grid(plt, len(fas))
    ylabel = _response_label(analysis)
    for k, (ax, fa) in enumerate(zip(axes, fas)):
        stats, positions = [], []
        for s in fa.levels:
            if s.count == 0:
                continue
            stats.append(
                {
                    "med": s.median,
                    "q1": s.q1,
                    "q3": s.q3,
                    "whislo": s.min,
                    "whishi": s.max,
                    "mean": s.mean,
                    "fliers": [],
                    "label": "",
                }
            )
            positions.append(s.level)
        if stats:
            ax.bxp(stats, positions=positions, showmeans=True, widths=0.5, manage_ticks=False)
        _level_axis(ax, fa)
        letter = f"({chr(ord('a') + k)}) " if len(fas) > 1 else ""
        ax.set(ylabel=ylabel, title=f"{letter}{fa.factor.name}")
        ax.grid(alpha=0.3, axis="y")
    if title:
        fig.suptitle(title)
    return _save(fig, plt, path)


def plot_level_means(
    analysis: StudyAnalysis,
    path: str | Path,
    *,
    factors: Sequence[str] | None = None,
    title: str = "",
    best: str = "",
) -> Path:
    """The range analysis: the level mean of the response against the level, one panel per factor.

    Each panel's title gives the factor, its range R = max − min level mean
    [unit of the response] and its rank (1 = largest R); the best level is
    ringed and the mean over all ok cases is drawn dashed.

    Parameters
    ----------
    analysis : StudyAnalysis
        The analysed study.
    path : str or Path
        PNG (or any matplotlib format) to write.
    factors : sequence of str, optional
        Parameter names (or labels) of the factors to show; default all, in a grid.
    title : str, optional
        Figure title.
    best : str, optional
        What the ringed best level means (``"best = highest critical speed"``; default from
        ``analysis.maximize``), in the legend of the first panel.

    Returns
    -------
    Path
        ``path``.
    """
    plt = _pyplot()
    best = best or f"best = {'highest' if analysis.maximize else 'lowest'} level mean"
    fas = _select(analysis, factors)
    fig, axes = _grid(plt, len(fas))
    ylabel = "level mean of " + _response_label(analysis)
    y_all = analysis.ok_response
    lo, hi = _limits([fa.means for fa in fas])
    for ax, fa in zip(axes, fas):
        x = np.arange(1, fa.factor.n_levels + 1)
        ax.plot(x, fa.means, "o-", lw=1.4)
        if fa.best_level is not None:
            ax.plot([fa.best_level], [fa.means[fa.best_level - 1]], "o", ms=12, mfc="none", color="C3", label=best)
        if y_all.size:
            ax.axhline(float(np.mean(y_all)), color="k", lw=0.8, ls="--")
        if lo is not None:
            ax.set_ylim(lo, hi)
        _level_axis(ax, fa)
        R = sig(fa.R, RESULT_DIGITS)
        unit = f" {scaled_unit(analysis.unit, 0)}".rstrip()
        ax.set(ylabel=ylabel, title=f"{fa.factor.name}: R = {R}{unit} (rank {fa.rank})")
        ax.grid(alpha=0.3)
    if fas and fas[0].best_level is not None:
        axes[0].legend(loc="best", fontsize=8)
    if title:
        fig.suptitle(title)
    return _save(fig, plt, path)


# -- helpers ------------------------------------------------------------------
def _select(analysis: StudyAnalysis, factors: Sequence[str] | None) -> list[FactorAnalysis]:
    if factors is None:
        return list(analysis.factors)
    if isinstance(factors, str):
        factors = [factors]
    fas = [analysis.factor(p) for p in factors]
    if not fas:
        raise InputError("no factors to plot")
    return fas


def _grid(plt, n: int):
    ncols = min(3, n)
    nrows = math.ceil(n / ncols)
    fig, axes = plt.subplots(nrows, ncols, figsize=(4.6 * ncols, 3.8 * nrows), squeeze=False)
    flat = list(axes.ravel())
    for ax in flat[n:]:
        ax.set_visible(False)
    return fig, flat[:n]


def _level_axis(ax, fa: FactorAnalysis) -> None:
    """Ticks at the levels, each with its number and value; the label names the factor and the values' unit
    (``level / K_px [MN/m]``: plain numbers when they are short, else scaled by 10^3k with the unit's prefix)."""
    f = fa.factor
    x = np.arange(1, f.n_levels + 1)
    scale = 10.0 ** level_scale(f)
    ax.set_xticks(x)
    ax.set_xticklabels([f"{k}\n{sig(v / scale, LEVEL_DIGITS)}" for k, v in zip(x, f.levels)])
    ax.set_xlim(0.4, f.n_levels + 0.6)
    ax.set_xlabel(f"level / {level_label(f)}")


def _response_label(analysis: StudyAnalysis) -> str:
    name = analysis.response_name.replace("_", " ")
    unit = scaled_unit(analysis.unit, 0)
    return name + (f" [{unit}]" if unit else "")


def _limits(series: list[np.ndarray]) -> tuple[float | None, float | None]:
    """Common y limits for the level-mean panels, so that the ranges compare at a glance."""
    v = np.concatenate([np.asarray(s, dtype=float) for s in series])
    v = v[np.isfinite(v)]
    if not v.size:
        return None, None
    lo, hi = float(v.min()), float(v.max())
    pad = 0.08 * (hi - lo) if hi > lo else max(abs(hi), 1.0) * 0.01
    return lo - pad, hi + pad
