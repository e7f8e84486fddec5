"""Analysis of a parameter study: level statistics, range analysis, variation range, storage.

A study varies a set of *factors* (model parameters, each with a list of
level values) over a set of *cases* — the rows of an orthogonal array such
as the paper's :math:`L_{25}(5^6)` (Table 3, factors and levels in Table 4)
or a full factorial. Each finished case is a JSON record::

    {"case": 3, "levels": [1, 3, 5, 2, 4, 3], "params": {"K_px": 8.544e6, ...},
     "response": 512.3, "response_name": "unsteady_critical_speed", "unit": "km/h",
     "status": "ok", "error": null, ...}

with 1-based level indices in the factor order. :func:`analyse` turns the
records into a :class:`StudyAnalysis`:

* per factor and level, the statistics of the response over the ok cases at
  that level — count, mean, minimum, maximum, median and the lower and upper
  quartiles (the paper's box plots, Fig. 25);
* the range analysis of orthogonal designs: :math:`R_j` = largest − smallest
  level mean of factor *j*, the factor ranking (largest :math:`R_j` first)
  and the best level of each factor;
* the variation range of the response (Sect. 3.5: "the maximum variation
  range can reach 73.23 % of the nominal value").

Failed cases are listed and counted but take no part in the statistics.
"""

from __future__ import annotations

import csv
import math
import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from railsim.atomic import atomic_write
from railsim.errors import InputError, UnknownNameError
from railsim.jsonout import strict

__all__ = ["Factor", "LevelStats", "FactorAnalysis", "StudyAnalysis", "analyse"]


@dataclass
class Factor:
    """One factor of a parameter study: a model parameter and its level values.

    Parameters
    ----------
    param : str
        Name of the model parameter (a key of the vehicle's ``params``).
    levels : list of float
        The parameter value at each level, level 1 first [SI units of the parameter].
    label : str, optional
        Display name for tables and plots (default: ``param``), e.g. ``"C_u/C_s"``.
    unit : str, optional
        Unit of the parameter values for labels, e.g. ``"N/m"`` (default: none).
    """

    param: str
    levels: list[float]
    label: str | None = None
    unit: str | None = None

    def __post_init__(self) -> None:
        self.levels = [float(v) for v in self.levels]
        if not self.levels:
            raise InputError(f"factor {self.param!r} has no levels")

    @property
    def name(self) -> str:
        """The display name: ``label`` if given, else ``param``."""
        return self.label or self.param

    @property
    def n_levels(self) -> int:
        """Number of levels."""
        return len(self.levels)


@dataclass(frozen=True)
class LevelStats:
    """Statistics of the response over the ok cases at one level of one factor.

    All statistics are in the unit of the response; they are NaN when the
    level has no ok case (``count == 0``). The quartiles are numpy's default
    (linear-interpolation) 25th and 75th percentiles.

    Attributes
    ----------
    level : int
        1-based level index.
    value : float
        Parameter value at this level [unit of the factor].
    count : int
        Number of ok cases at this level.
    mean, min, max, median, q1, q3 : float
        Mean, minimum, maximum, median, lower and upper quartile of the response.
    """

    level: int
    value: float
    count: int
    mean: float
    min: float
    max: float
    median: float
    q1: float
    q3: float

    STATS = ("count", "mean", "min", "max", "median", "q1", "q3")

    @classmethod
    def of(cls, level: int, value: float, y: np.ndarray) -> LevelStats:
        """Statistics of the responses ``y`` (finite values only) at one level."""
        y = np.asarray(y, dtype=float)
        if y.size == 0:
            nan = math.nan
            return cls(level, value, 0, nan, nan, nan, nan, nan, nan)
        q1, med, q3 = (float(v) for v in np.percentile(y, [25.0, 50.0, 75.0]))
        return cls(level, value, int(y.size), float(np.mean(y)), float(y.min()), float(y.max()), med, q1, q3)

    def as_dict(self) -> dict:
        """The statistics as a plain dict (NaN kept; see :func:`railsim.jsonout.strict`)."""
        return {"level": self.level, "value": self.value, **{k: getattr(self, k) for k in self.STATS}}


@dataclass
class FactorAnalysis:
    """Level statistics and range analysis of one factor.

    Attributes
    ----------
    factor : Factor
        The factor.
    levels : list of LevelStats
        Statistics per level, level 1 first.
    R : float
        Range of the level means, max − min over the levels with ok cases
        [unit of the response]; NaN when no level has an ok case.
    rank : int
        1-based position in the ranking (1 = largest R; factors with NaN R last).
    best_level : int or None
        1-based level with the best mean (largest when the study maximizes the
        response, smallest otherwise); None when no level has an ok case.
    """

    factor: Factor
    levels: list[LevelStats]
    R: float
    rank: int = 0
    best_level: int | None = None

    @property
    def means(self) -> np.ndarray:
        """Level means, level 1 first (NaN for levels without ok cases) [unit of the response]."""
        return np.array([s.mean for s in self.levels])

    def stat(self, name: str) -> np.ndarray:
        """One statistic (``"count"``, ``"mean"``, ``"min"``, ``"max"``, ``"median"``, ``"q1"``, ``"q3"``) per level."""
        return np.array([getattr(s, name) for s in self.levels])


@dataclass
class StudyAnalysis:
    """The analysed results of a parameter study; build it with :func:`analyse`.

    Attributes
    ----------
    factors : list of FactorAnalysis
        One entry per factor, in the study's factor order.
    case : numpy.ndarray of int, shape (n_cases,)
        Case numbers, ascending.
    level_index : numpy.ndarray of int, shape (n_cases, n_factors)
        1-based level index of each factor in each case.
    param_value : numpy.ndarray of float, shape (n_cases, n_factors)
        Parameter value of each factor in each case [units of the factors].
    response : numpy.ndarray of float, shape (n_cases,)
        Response of each case, NaN for failed cases [``unit``].
    status : list of str
        ``"ok"`` or ``"failed"`` per case.
    error : list of str or None
        One-line error message per failed case, None for ok cases.
    response_name, unit : str
        Name and unit of the response (from the records).
    nominal : float or None
        Nominal value of the response (the response of the nominal vehicle) [``unit``].
    maximize : bool
        Whether a larger response is better (it is for a critical speed).
    """

    factors: list[FactorAnalysis]
    case: np.ndarray
    level_index: np.ndarray
    param_value: np.ndarray
    response: np.ndarray
    status: list[str]
    error: list[str | None]
    response_name: str = "response"
    unit: str = ""
    nominal: float | None = None
    maximize: bool = True

    # -- counts and overall measures --------------------------------------
    @property
    def ok_mask(self) -> np.ndarray:
        """Boolean mask of the ok cases (those used in the statistics)."""
        return np.array([s == "ok" for s in self.status], dtype=bool)

    @property
    def n_ok(self) -> int:
        """Number of ok cases."""
        return int(self.ok_mask.sum())

    @property
    def n_failed(self) -> int:
        """Number of failed cases."""
        return int(self.case.size - self.n_ok)

    @property
    def failed(self) -> list[dict]:
        """The failed cases: ``{"case", "levels", "error"}`` each, in case order."""
        return [
            {"case": int(c), "levels": [int(i) for i in lv], "error": e}
            for c, lv, s, e in zip(self.case, self.level_index, self.status, self.error)
            if s != "ok"
        ]

    @property
    def ok_response(self) -> np.ndarray:
        """Responses of the ok cases [``unit``]."""
        return self.response[self.ok_mask]

    @property
    def response_min(self) -> float:
        """Smallest response over the ok cases (NaN if none) [``unit``]."""
        y = self.ok_response
        return float(y.min()) if y.size else math.nan

    @property
    def response_max(self) -> float:
        """Largest response over the ok cases (NaN if none) [``unit``]."""
        y = self.ok_response
        return float(y.max()) if y.size else math.nan

    @property
    def variation_range(self) -> float:
        """Relative variation range (max − min)/min of the response over the ok cases [-].

        NaN without ok cases or when the minimum is zero. See
        :attr:`variation_range_nominal` for the measure relative to the
        nominal value.
        """
        lo, hi = self.response_min, self.response_max
        if not np.isfinite(lo) or lo == 0.0:
            return math.nan
        return (hi - lo) / lo

    @property
    def variation_range_nominal(self) -> float | None:
        """Variation range relative to the nominal value, (max − min)/nominal [-].

        This is the measure of the paper's Sect. 3.5, "the maximum variation
        range can reach 73.23 % of the nominal value" (0.7323 here): the spread
        of the response over the study divided by the nominal response (the
        critical speed of the nominal vehicle, 538 km/h under unsteady loads).
        None when no nominal value was given; NaN without ok cases.
        """
        if self.nominal is None:
            return None
        if self.nominal == 0.0 or self.n_ok == 0:
            return math.nan
        return (self.response_max - self.response_min) / self.nominal

    @property
    def ranking(self) -> list[str]:
        """Factor parameters ordered by their range R, largest first (NaN R last)."""
        return [fa.factor.param for fa in sorted(self.factors, key=lambda fa: fa.rank)]

    @property
    def R(self) -> dict[str, float]:
        """Range R of the level means per factor parameter [``unit``]."""
        return {fa.factor.param: fa.R for fa in self.factors}

    def factor(self, param: str) -> FactorAnalysis:
        """The analysis of the factor with parameter name (or label) ``param``."""
        for fa in self.factors:
            if param in (fa.factor.param, fa.factor.label):
                return fa
        raise UnknownNameError(f"no factor {param!r}; factors: {[fa.factor.param for fa in self.factors]}")

    # -- output -------------------------------------------------------------
    def summary(self) -> dict:
        """A strict-JSON-ready summary (NaN as None, plain Python values).

        Returns
        -------
        dict
            ``factors`` (per factor: ``param``, ``label``, ``unit``, ``levels``
            (values), ``level_stats`` (list of per-level dicts), ``R``, ``rank``,
            ``best_level``), ``ranking`` (parameter names, largest R first),
            ``variation_range`` ((max − min)/min), ``variation_range_nominal``
            ((max − min)/nominal, None without a nominal value), ``ok`` and
            ``failed`` (counts), ``failed_cases`` (case, levels, error), and
            ``response_name``, ``unit``, ``nominal``, ``response_min``,
            ``response_max``, ``maximize``.
        """
        out = {
            "response_name": self.response_name,
            "unit": self.unit,
            "nominal": self.nominal,
            "maximize": self.maximize,
            "factors": [
                {
                    "param": fa.factor.param,
                    "label": fa.factor.label,
                    "unit": fa.factor.unit,
                    "levels": list(fa.factor.levels),
                    "level_stats": [s.as_dict() for s in fa.levels],
                    "R": fa.R,
                    "rank": fa.rank,
                    "best_level": fa.best_level,
                }
                for fa in self.factors
            ],
            "ranking": self.ranking,
            "variation_range": self.variation_range,
            "variation_range_nominal": self.variation_range_nominal,
            "response_min": self.response_min,
            "response_max": self.response_max,
            "ok": self.n_ok,
            "failed": self.n_failed,
            "failed_cases": self.failed,
        }
        return strict(out)

    def format_levels(self) -> str:
        """A text table of each factor's level values in its unit (scaled by a power of 10, as the plots),
        and the span of the levels, every value to :data:`LEVEL_DIGITS` significant digits."""
        n_lev = max(fa.factor.n_levels for fa in self.factors)
        labels = [level_label(fa.factor) for fa in self.factors]
        name_w = max(10, *(len(lab) for lab in labels))
        head = f"{'factor [unit]':<{name_w}} " + " ".join(f"{'L' + str(k + 1):>10}" for k in range(n_lev))
        head += f"  {'span of the levels'}"
        lines = ["factor levels (the values each level sets)", head, "-" * len(head)]
        for fa, lab in zip(self.factors, labels):
            f = fa.factor
            scale = 10.0 ** level_scale(f)
            cells = [sig(v / scale, LEVEL_DIGITS) for v in f.levels] + [""] * (n_lev - f.n_levels)
            lo, hi = min(f.levels) / scale, max(f.levels) / scale
            span = f"{sig(lo, LEVEL_DIGITS)} to {sig(hi, LEVEL_DIGITS)}"
            lines.append(f"{lab:<{name_w}} " + " ".join(f"{c:>10}" for c in cells) + f"  {span}")
        return "\n".join(lines)

    def format_table(self, best: str = "") -> str:
        """A text table of the level means and R per factor, then the ranking and variation range.

        Every mean and R has :data:`RESULT_DIGITS` significant digits; ``best``
        says what the best level is (``"best = highest critical speed"``;
        default from :attr:`maximize`).
        """
        n_lev = max(fa.factor.n_levels for fa in self.factors)
        shown = scaled_unit(self.unit, 0)
        unit = f" [{shown}]" if shown else ""
        best = best or f"best = {'highest' if self.maximize else 'lowest'} {self.response_name}"
        name_w = max(10, *(len(_label(fa.factor)) for fa in self.factors))
        head = f"{'factor':<{name_w}} " + " ".join(f"{'L' + str(k + 1):>10}" for k in range(n_lev))
        head += f" {'R':>10} {'rank':>4} {'best':>4}"
        lines = [
            f"level means of {self.response_name}{unit}; R = largest - smallest level mean; column best: the level "
            f"with the {'highest' if self.maximize else 'lowest'} mean ({best})",
            head,
            "-" * len(head),
        ]
        for fa in self.factors:
            cells = [_fmt(m) for m in fa.means] + [""] * (n_lev - fa.factor.n_levels)
            best = "" if fa.best_level is None else str(fa.best_level)
            lines.append(
                f"{_label(fa.factor):<{name_w}} "
                + " ".join(f"{c:>10}" for c in cells)
                + f" {_fmt(fa.R):>10} {fa.rank:>4} {best:>4}"
            )
        lines.append("")
        lines.append("ranking (largest R first): " + " > ".join(_label(self.factor(p).factor) for p in self.ranking))
        lines.append(
            f"cases: {self.n_ok} ok, {self.n_failed} failed; {self.response_name} from "
            f"{_fmt(self.response_min)} to {_fmt(self.response_max)}{unit}"
        )
        vr = self.variation_range
        line = f"variation range (max - min)/min = {_pct(vr)}"
        if self.nominal is not None:
            line += f"; (max - min)/nominal = {_pct(self.variation_range_nominal)} (nominal {_fmt(self.nominal)}{unit})"
        lines.append(line)
        for f in self.failed:
            lines.append(f"  failed case {f['case']} (levels {f['levels']}): {f['error']}")
        return "\n".join(lines)

    def to_xarray(self):
        """The study as an :class:`xarray.Dataset`.

        Returns
        -------
        xarray.Dataset
            * ``response`` (case) [``unit``], NaN for failed cases, with
              coordinates ``case``; per factor ``level_<name>`` (1-based level
              index) and ``<name>`` (parameter value); ``status``; ``error``
              (empty string for ok cases);
            * per factor, over dim ``level`` (1 … the largest number of levels,
              NaN/0 beyond a factor's own levels): ``<name>_value``,
              ``<name>_count``, ``<name>_mean``, ``<name>_min``, ``<name>_max``,
              ``<name>_median``, ``<name>_q1``, ``<name>_q3``;
            * over dim ``factor`` (the parameter names): ``range_R``, ``rank``,
              ``best_level`` (0 when undefined);
            * attrs ``response_name``, ``unit``, ``variation_range``,
              ``variation_range_nominal`` and ``nominal`` (only with a nominal
              value), ``ranking`` (comma-separated parameter names), ``n_ok``,
              ``n_failed``, ``maximize`` (0/1).

            ``<name>`` is the parameter name with characters that NetCDF does
            not allow replaced by ``_``; each variable's ``param`` attribute
            holds the original name.
        """
        import xarray as xr

        n_lev = max(fa.factor.n_levels for fa in self.factors)
        level = np.arange(1, n_lev + 1, dtype=np.int32)
        coords: dict = {
            "case": ("case", self.case.astype(np.int32)),
            "level": ("level", level),
            "factor": ("factor", [fa.factor.param for fa in self.factors]),
        }
        data: dict = {
            "response": (
                ("case",),
                self.response.astype(float),
                {"units": self.unit, "long_name": self.response_name},
            )
        }
        names = _netcdf_names([fa.factor.param for fa in self.factors])
        for j, (fa, name) in enumerate(zip(self.factors, names)):
            f = fa.factor
            fattrs = {"param": f.param, "label": f.name, "units": f.unit or ""}
            coords[f"level_{name}"] = ("case", self.level_index[:, j].astype(np.int32), {"param": f.param})
            coords[name] = ("case", self.param_value[:, j].astype(float), fattrs)
            pad = n_lev - f.n_levels
            data[f"{name}_value"] = (("level",), np.concatenate([f.levels, np.full(pad, np.nan)]), fattrs)
            for stat in LevelStats.STATS:
                v = fa.stat(stat)
                if stat == "count":
                    v = np.concatenate([v, np.zeros(pad)]).astype(np.int32)
                    attrs = {"param": f.param}
                else:
                    v = np.concatenate([v, np.full(pad, np.nan)])
                    attrs = {"param": f.param, "units": self.unit}
                data[f"{name}_{stat}"] = (("level",), v, attrs)
        coords["status"] = ("case", np.array(self.status, dtype=str))
        coords["error"] = ("case", np.array([e or "" for e in self.error], dtype=str))
        data["range_R"] = (("factor",), np.array([fa.R for fa in self.factors]), {"units": self.unit})
        data["rank"] = (("factor",), np.array([fa.rank for fa in self.factors], dtype=np.int32))
        data["best_level"] = (
            ("factor",),
            np.array([fa.best_level or 0 for fa in self.factors], dtype=np.int32),
        )
        attrs = {
            "response_name": self.response_name,
            "unit": self.unit,
            "variation_range": self.variation_range,
            "ranking": ",".join(self.ranking),
            "n_ok": self.n_ok,
            "n_failed": self.n_failed,
            "maximize": int(self.maximize),
        }
        if self.nominal is not None:
            attrs["nominal"] = float(self.nominal)
            attrs["variation_range_nominal"] = float(self.variation_range_nominal)
        return xr.Dataset(data, coords=coords, attrs=attrs)

    def save_netcdf(self, path: str | Path) -> Path:
        """Write :meth:`to_xarray` to NetCDF (scipy engine), atomically.

        Parameters
        ----------
        path : str or Path
            Destination; written to a temporary file in the same directory, then renamed.

        Returns
        -------
        Path
            ``path``.
        """
        ds = self.to_xarray()
        return atomic_write(Path(path), lambda tmp: ds.to_netcdf(tmp, engine="scipy"))

    def write_csv(self, path: str | Path) -> Path:
        """Write one row per case to CSV, atomically.

        Columns: ``case``, ``level_<param>`` per factor, ``<param>`` per factor
        (parameter values), ``response`` (empty for failed cases), ``status``,
        ``error`` (empty for ok cases). Floats are written in full precision.

        Parameters
        ----------
        path : str or Path
            Destination; written to a temporary file in the same directory, then renamed.

        Returns
        -------
        Path
            ``path``.
        """
        params = [fa.factor.param for fa in self.factors]
        header = ["case", *(f"level_{p}" for p in params), *params, "response", "status", "error"]

        def write(tmp: Path) -> None:
            with open(tmp, "w", newline="", encoding="utf-8") as fh:
                w = csv.writer(fh)
                w.writerow(header)
                for i in range(self.case.size):
                    y = self.response[i]
                    w.writerow(
                        [
                            int(self.case[i]),
                            *(int(v) for v in self.level_index[i]),
                            *(repr(float(v)) for v in self.param_value[i]),
                            repr(float(y)) if np.isfinite(y) else "",
                            self.status[i],
                            self.error[i] or "",
                        ]
                    )

        return atomic_write(Path(path), write)


def analyse(
    cases: Sequence[dict],
    factors: Sequence[Factor],
    *,
    nominal: float | None = None,
    maximize: bool = True,
) -> StudyAnalysis:
    """Analyse the finished cases of a parameter study.

    Parameters
    ----------
    cases : sequence of dict
        Case records (``case``, ``levels`` (1-based, one per factor in factor
        order), ``params``, ``response``, ``response_name``, ``unit``,
        ``status``, ``error``, …). A case counts as ok when its ``status`` is
        ``"ok"`` and its ``response`` is a finite number; every other case is
        failed (an "ok" record without a finite response is reported as failed
        with an explanatory error). Failed cases are listed and counted but not
        used in any statistic.
    factors : sequence of Factor
        The study's factors, in the order of the records' ``levels``.
    nominal : float, optional
        Nominal response (the nominal vehicle's value) [unit of the response];
        enables :attr:`StudyAnalysis.variation_range_nominal`, the paper's
        measure ("73.23 % of the nominal value").
    maximize : bool, optional
        Whether a larger response is better (default True, as for a critical
        speed); decides each factor's ``best_level``.

    Returns
    -------
    StudyAnalysis
        Level statistics, range analysis (R, ranking, best levels), variation
        ranges and the per-case table.

    Raises
    ------
    ValueError
        For no factors, duplicate case numbers, a ``levels`` list of the wrong
        length or with an index out of range, a ``params`` value that disagrees
        with its level's value, or records with different response names or units.
    """
    factors = list(factors)
    if not factors:
        raise InputError("a study needs at least one factor")
    _netcdf_names([f.param for f in factors])  # fail early on names that clash in NetCDF
    records = sorted(cases, key=lambda r: int(r["case"]))
    nums = [int(r["case"]) for r in records]
    if len(set(nums)) != len(nums):
        dup = sorted({n for n in nums if nums.count(n) > 1})
        raise InputError(f"duplicate case numbers: {dup}")

    n, m = len(records), len(factors)
    level_index = np.zeros((n, m), dtype=int)
    param_value = np.zeros((n, m))
    response = np.full(n, np.nan)
    status: list[str] = []
    error: list[str | None] = []
    resp_names, units = set(), set()
    for i, r in enumerate(records):
        lv = list(r["levels"])
        if len(lv) != m:
            raise InputError(f"case {nums[i]}: {len(lv)} level indices for {m} factors")
        params = r.get("params") or {}
        for j, (f, k) in enumerate(zip(factors, lv)):
            k = int(k)
            if not 1 <= k <= f.n_levels:
                raise InputError(f"case {nums[i]}: level {k} of {f.param!r} outside 1..{f.n_levels}")
            level_index[i, j] = k
            param_value[i, j] = f.levels[k - 1]
            if f.param in params and params[f.param] is not None:
                v = float(params[f.param])
                if not math.isclose(v, f.levels[k - 1], rel_tol=1e-9, abs_tol=1e-300):
                    raise InputError(
                        f"case {nums[i]}: {f.param} = {v!r} but level {k} of the factor is {f.levels[k - 1]!r}"
                    )
        if r.get("response_name") is not None:
            resp_names.add(str(r["response_name"]))
        if r.get("unit") is not None:
            units.add(str(r["unit"]))
        y = r.get("response")
        y = math.nan if y is None else float(y)
        if r.get("status") == "ok" and math.isfinite(y):
            response[i] = y
            status.append("ok")
            error.append(None)
        else:
            status.append("failed")
            err = r.get("error")
            if r.get("status") == "ok":
                err = f"status ok but response is not a finite number ({r.get('response')!r})"
            error.append(_one_line(err) if err else "failed (no error message)")
    if len(resp_names) > 1 or len(units) > 1:
        raise InputError(f"records mix responses: names {sorted(resp_names)}, units {sorted(units)}")

    ok = np.array([s == "ok" for s in status], dtype=bool)
    fas = []
    for j, f in enumerate(factors):
        stats = [
            LevelStats.of(k, f.levels[k - 1], response[ok & (level_index[:, j] == k)]) for k in range(1, f.n_levels + 1)
        ]
        means = np.array([s.mean for s in stats])
        have = np.isfinite(means)
        if have.any():
            R = float(means[have].max() - means[have].min())
            pick = np.nanargmax if maximize else np.nanargmin
            best = int(pick(means)) + 1
        else:
            R, best = math.nan, None
        fas.append(FactorAnalysis(f, stats, R, best_level=best))
    # ranking: largest R first, NaN last, ties in factor order
    order = sorted(range(m), key=lambda j: (not np.isfinite(fas[j].R), -fas[j].R if np.isfinite(fas[j].R) else 0, j))
    for rank, j in enumerate(order, start=1):
        fas[j].rank = rank

    return StudyAnalysis(
        factors=fas,
        case=np.array(nums, dtype=int),
        level_index=level_index,
        param_value=param_value,
        response=response,
        status=status,
        error=error,
        response_name=resp_names.pop() if resp_names else "response",
        unit=units.pop() if units else "",
        nominal=None if nominal is None else float(nominal),
        maximize=maximize,
    )


# -- helpers ------------------------------------------------------------------
def _label(f: Factor) -> str:
    return f.name + (f" [{f.unit}]" if f.unit else "")


#: Significant digits of the level values in reports and plots (the paper's Table 4 has five).
LEVEL_DIGITS = 5
#: Significant digits of the level means, ranges R and response values in reports and plots.
RESULT_DIGITS = 4
#: SI prefixes by power of ten, for units that take one.
PREFIXES = {-9: "n", -6: "µ", -3: "m", 3: "k", 6: "M", 9: "G"}
#: Units whose first symbol takes an SI prefix (N/m -> MN/m, N s/m -> kN s/m, Hz -> kHz).
PREFIXABLE = ("N", "Hz", "Pa", "W", "J")


def sig(v: float | None, digits: int = RESULT_DIGITS) -> str:
    """``v`` to ``digits`` significant digits, trailing zeros kept (``6.000``, ``47.00``, ``0.2116``); ``-`` for none.

    Magnitudes from 1e-4 to 1e6 are written without an exponent.
    """
    if v is None or not np.isfinite(v):
        return "-"
    if v == 0:
        return "0"
    if not 1e-4 <= abs(v) < 10.0**max(digits, 6):
        return f"{v:.{digits - 1}e}"
    decimals = max(digits - 1 - math.floor(math.log10(abs(float(f"{v:.{digits - 1}e}")))), 0)
    return f"{v:.{decimals}f}"


def level_scale(f: Factor) -> int:
    """The power of ten (a multiple of 3) the level values of ``f`` are shown in: 0 for values in [1e-2, 1e4)."""
    values = np.asarray(f.levels, dtype=float)
    big = float(np.max(np.abs(values))) if values.size else 0.0
    if math.isfinite(big) and big > 0 and not 1e-2 <= big < 1e4:
        return 3 * math.floor(math.log10(big) / 3)
    return 0


def scaled_unit(unit: str | None, exp: int) -> str:
    """The unit of values divided by ``10**exp``: ``MN/m`` (N/m, 6), ``kN s/m``, ``10^3 kg``, ``×10^-3`` (no unit)."""
    unit = (unit or "").strip()
    if unit == "1":
        unit = ""
    if not exp:
        return unit
    first = unit.replace("/", " ").split(" ")[0] if unit else ""
    if first in PREFIXABLE and exp in PREFIXES:
        return PREFIXES[exp] + unit
    return f"10^{exp} {unit}" if unit else f"×10^{exp}"


def level_label(f: Factor) -> str:
    """The factor's name and the unit its level values are shown in: ``K_px [MN/m]``, ``f_a [Hz]``, ``C_u/C_s``."""
    unit = scaled_unit(f.unit, level_scale(f))
    return f.name + (f" [{unit}]" if unit else "")


def _fmt(v: float | None) -> str:
    return sig(v, RESULT_DIGITS)


def _pct(v: float | None) -> str:
    if v is None or not np.isfinite(v):
        return "-"
    return f"{100 * v:.2f} %"


def _one_line(s) -> str:
    return " ".join(str(s).split())


def _netcdf_names(params: list[str]) -> list[str]:
    """NetCDF-safe variable names for the parameters (letters, digits, ``_``), unique."""
    out = []
    for p in params:
        s = re.sub(r"[^A-Za-z0-9_]", "_", p)
        if not s or not (s[0].isalpha() or s[0] == "_"):
            s = "_" + s
        out.append(s)
    if len(set(out)) != len(out):
        raise InputError(f"factor parameters {params} are not distinct (as NetCDF names: {out})")
    return out
