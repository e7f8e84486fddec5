"""Analysis of parameter studies: level statistics, range analysis, storage and plots (synthetic cases)."""

from __future__ import annotations

import csv
import itertools
import json

import numpy as np
import pytest

from railsim.studies.analysis import Factor, StudyAnalysis, analyse

# the paper's Table 4 (levels 1..5; level 3 is the nominal vehicle)
FACTORS = [
    Factor("K_px", [8.544e6, 9.612e6, 1.068e7, 1.1748e7, 1.2816e7], unit="N/m"),
    Factor("K_py", [5.984e6, 6.732e6, 7.48e6, 8.228e6, 8.976e6], unit="N/m"),
    Factor("K_sx1", [1.4112e7, 1.5876e7, 1.764e7, 1.9404e7, 2.1168e7], unit="N/m"),
    Factor("C_sy", [4.704e4, 5.292e4, 5.88e4, 6.468e4, 7.056e4], unit="N s/m"),
    Factor("f_a", [0.8, 0.9, 1.0, 1.1, 1.2], unit="Hz"),
    Factor("C_u_ratio", [0.16, 0.18, 0.20, 0.22, 0.24], label="C_u/C_s"),
]

# known zero-sum integer level effects [km/h]: level means are then exactly 500 + effect
EFFECTS = np.array(
    [
        [-4, -2, 0, 2, 4],  # R = 8
        [3, -1, -1, -1, 0],  # R = 4
        [10, 5, 0, -5, -10],  # R = 20
        [-1, 0, 0, 0, 1],  # R = 2
        [-30, -10, 0, 15, 25],  # R = 55
        [6, 6, -4, -4, -4],  # R = 10
    ]
)
R_TRUE = EFFECTS.max(axis=1) - EFFECTS.min(axis=1)
RANKING = ["f_a", "K_sx1", "C_u_ratio", "K_px", "K_py", "C_sy"]
BASE = 500.0
NOMINAL = 538.0

# the paper's Table 3, L25(5^6)
PAPER_L25 = [
    [1, 1, 1, 1, 1, 1],
    [1, 2, 3, 4, 5, 2],
    [1, 3, 5, 2, 4, 3],
    [1, 4, 2, 5, 3, 4],
    [1, 5, 4, 3, 2, 5],
    [2, 1, 5, 4, 3, 5],
    [2, 2, 2, 2, 2, 1],
    [2, 3, 4, 5, 1, 2],
    [2, 4, 1, 3, 5, 3],
    [2, 5, 3, 1, 4, 4],
    [3, 1, 4, 2, 5, 4],
    [3, 2, 1, 5, 4, 5],
    [3, 3, 3, 3, 3, 1],
    [3, 4, 5, 1, 2, 2],
    [3, 5, 2, 4, 1, 3],
    [4, 1, 3, 5, 2, 3],
    [4, 2, 5, 3, 1, 4],
    [4, 3, 2, 1, 5, 5],
    [4, 4, 4, 4, 4, 1],
    [4, 5, 1, 2, 3, 2],
    [5, 1, 2, 3, 4, 2],
    [5, 2, 4, 1, 3, 3],
    [5, 3, 1, 4, 2, 4],
    [5, 4, 3, 2, 1, 5],
    [5, 5, 5, 5, 5, 1],
]


def l25() -> list[list[int]]:
    """An L25(5^6) orthogonal array: rows (a, b) with columns a, b, a+b, a+2b, a+3b, a+4b (mod 5), 1-based."""
    return [[a + 1, b + 1, *((a + k * b) % 5 + 1 for k in range(1, 5))] for a in range(5) for b in range(5)]


def make_cases(design, factors=FACTORS, effects=EFFECTS, failed=()) -> list[dict]:
    """Case records with the lead's schema and an additive response 500 + Σ effect [km/h]."""
    cases = []
    for n, row in enumerate(design, start=1):
        ok = n not in failed
        cases.append(
            {
                "case": n,
                "levels": list(row),
                "params": {f.param: f.levels[k - 1] for f, k in zip(factors, row)},
                "response": BASE + float(sum(effects[j][k - 1] for j, k in enumerate(row))) if ok else None,
                "response_name": "unsteady_critical_speed",
                "unit": "km/h",
                "status": "ok" if ok else "failed",
                "error": None if ok else "RuntimeError: no hunting\nstate found",
                "model_hash": "abc",
                "versions": {"railsim": "0.1.0"},
                "wall_s": 1.0,
                "details": {},
            }
        )
    return cases


@pytest.fixture()
def study() -> StudyAnalysis:
    return analyse(make_cases(l25()), FACTORS, nominal=NOMINAL)


@pytest.fixture()
def study_failed() -> StudyAnalysis:
    # shuffled order on purpose: the analysis sorts by case number
    cases = make_cases(l25(), failed=(7,))
    return analyse(cases[::-1], FACTORS, nominal=NOMINAL)


@pytest.mark.parametrize("design", [l25(), PAPER_L25], ids=["constructed", "paper_table3"])
def test_design_is_orthogonal(design):
    a = np.array(design)
    assert a.shape == (25, 6)
    for i, j in itertools.combinations(range(6), 2):
        pairs = {(int(x), int(y)) for x, y in a[:, [i, j]]}
        assert len(pairs) == 25  # every pair of levels exactly once


@pytest.mark.parametrize("design", [l25(), PAPER_L25], ids=["constructed", "paper_table3"])
def test_level_means_recover_effects(design):
    an = analyse(make_cases(design), FACTORS)
    for fa, eff, r in zip(an.factors, EFFECTS, R_TRUE):
        assert fa.stat("count").tolist() == [5] * 5
        np.testing.assert_array_equal(fa.means, BASE + eff)  # exact: orthogonality, zero-sum integer effects
        assert fa.R == r
        assert fa.best_level == int(np.argmax(eff)) + 1
    assert an.ranking == RANKING
    assert [fa.rank for fa in an.factors] == [RANKING.index(f.param) + 1 for f in FACTORS]


def test_best_level_when_minimizing():
    an = analyse(make_cases(l25()), FACTORS, maximize=False)
    assert [fa.best_level for fa in an.factors] == [int(np.argmin(e)) + 1 for e in EFFECTS]


def test_level_statistics_match_numpy(study):
    y = study.response
    for j, fa in enumerate(study.factors):
        for s in fa.levels:
            sel = y[study.level_index[:, j] == s.level]
            assert s.value == FACTORS[j].levels[s.level - 1]
            assert s.min == sel.min() and s.max == sel.max()
            assert s.median == np.median(sel)
            assert s.q1 == np.percentile(sel, 25) and s.q3 == np.percentile(sel, 75)
            assert s.mean == pytest.approx(np.mean(sel), rel=1e-15)


def test_variation_range(study):
    y = np.array([c["response"] for c in make_cases(l25())])
    assert study.response_min == y.min() and study.response_max == y.max()
    assert study.variation_range == (y.max() - y.min()) / y.min()
    assert study.variation_range_nominal == (y.max() - y.min()) / NOMINAL
    assert analyse(make_cases(l25()), FACTORS).variation_range_nominal is None


def test_failed_cases_excluded_and_counted(study_failed):
    an = study_failed
    assert an.n_ok == 24 and an.n_failed == 1
    assert an.case.tolist() == list(range(1, 26))
    assert an.failed == [{"case": 7, "levels": l25()[6], "error": "RuntimeError: no hunting state found"}]
    assert np.isnan(an.response[6])
    row = l25()[6]
    ok_y = np.array([c["response"] for c in make_cases(l25()) if c["case"] != 7])
    ok_lv = np.array([r for n, r in enumerate(l25(), start=1) if n != 7])
    for j, fa in enumerate(an.factors):
        counts = fa.stat("count").tolist()
        assert counts == [4 if k == row[j] else 5 for k in range(1, 6)]
        for s in fa.levels:
            sel = ok_y[ok_lv[:, j] == s.level]
            assert s.mean == pytest.approx(sel.mean(), rel=1e-15)
            assert s.q1 == np.percentile(sel, 25) and s.q3 == np.percentile(sel, 75)
            assert s.median == np.median(sel)
    assert an.variation_range == (ok_y.max() - ok_y.min()) / ok_y.min()


def test_ok_status_without_response_counts_as_failed():
    cases = make_cases(l25())
    cases[0]["response"] = float("nan")
    an = analyse(cases, FACTORS)
    assert an.n_failed == 1 and an.failed[0]["case"] == 1 and "not a finite number" in an.failed[0]["error"]


def test_summary_is_strict_json(study_failed):
    s = study_failed.summary()
    text = json.dumps(s, allow_nan=False)
    back = json.loads(text)
    assert back["ok"] == 24 and back["failed"] == 1
    assert back["ranking"] == study_failed.ranking
    assert back["variation_range"] == study_failed.variation_range
    assert back["variation_range_nominal"] == study_failed.variation_range_nominal
    assert [f["param"] for f in back["factors"]] == [f.param for f in FACTORS]
    f0 = back["factors"][0]
    assert set(f0) >= {"param", "levels", "level_stats", "R", "rank"}
    assert set(f0["level_stats"][0]) >= {"level", "value", "count", "mean", "min", "max", "median", "q1", "q3"}
    assert back["failed_cases"][0]["case"] == 7


def test_summary_strict_with_empty_levels():
    # all cases failed: every statistic undefined, still strict JSON with None
    an = analyse(make_cases(l25(), failed=range(1, 26)), FACTORS, nominal=NOMINAL)
    s = an.summary()
    json.dumps(s, allow_nan=False)
    assert s["ok"] == 0 and s["failed"] == 25
    assert s["variation_range"] is None and s["variation_range_nominal"] is None
    assert s["factors"][0]["R"] is None and s["factors"][0]["level_stats"][0]["mean"] is None
    assert "0 ok, 25 failed" in an.format_table()


def test_format_table(study_failed):
    t = study_failed.format_table()
    assert "K_px [N/m]" in t and "C_u/C_s" in t
    assert "ranking (largest R first): f_a [Hz] > K_sx1 [N/m]" in t
    assert "24 ok, 1 failed" in t and "failed case 7" in t
    assert "(max - min)/nominal" in t


def test_to_xarray_netcdf_round_trip(study_failed, tmp_path):
    import xarray as xr

    ds = study_failed.to_xarray()
    assert ds["response"].dims == ("case",)
    assert ds["f_a_mean"].dims == ("level",)
    np.testing.assert_array_equal(ds["range_R"].values, [fa.R for fa in study_failed.factors])
    assert ds["rank"].values.tolist() == [fa.rank for fa in study_failed.factors]
    assert ds.attrs["ranking"] == ",".join(study_failed.ranking)
    assert str(ds["status"].values[6]) == "failed" and str(ds["error"].values[0]) == ""
    np.testing.assert_array_equal(ds["level_K_py"].values, study_failed.level_index[:, 1])
    np.testing.assert_array_equal(ds["C_sy"].values, study_failed.param_value[:, 3])

    path = study_failed.save_netcdf(tmp_path / "sub" / "study.nc")
    assert path.is_file() and [p.name for p in path.parent.iterdir()] == ["study.nc"]  # no temp file left
    with xr.open_dataset(path, engine="scipy") as back:
        back.load()
    assert set(back.variables) == set(ds.variables)
    for name in ds.variables:
        a, b = ds[name].values, back[name].values
        if a.dtype.kind in "US":
            assert [str(v) for v in a] == [str(v) for v in b], name
        else:
            np.testing.assert_array_equal(a, b, err_msg=name)
        assert ds[name].dims == back[name].dims
    for k, v in ds.attrs.items():
        assert back.attrs[k] == v, k


def test_netcdf_round_trip_factorial_unequal_levels(tmp_path):
    import xarray as xr

    factors = [Factor("a/b", [1.0, 2.0, 3.0]), Factor("c", [10.0, 20.0])]
    eff = [[-1, 0, 1], [-2, 2]]
    design = [list(r) for r in itertools.product([1, 2, 3], [1, 2])]
    an = analyse(make_cases(design, factors, eff), factors)
    assert an.factor("a/b").means.tolist() == [499.0, 500.0, 501.0]
    assert an.factor("c").means.tolist() == [498.0, 502.0]
    assert an.ranking == ["c", "a/b"]
    ds = an.to_xarray()
    assert ds.sizes["level"] == 3
    assert np.isnan(ds["c_mean"].values[2]) and ds["c_count"].values[2] == 0
    assert ds["a_b"].attrs["param"] == "a/b"
    with xr.open_dataset(an.save_netcdf(tmp_path / "f.nc"), engine="scipy") as back:
        np.testing.assert_array_equal(back["c_mean"].values, ds["c_mean"].values)
        np.testing.assert_array_equal(back["response"].values, ds["response"].values)
        assert "variation_range_nominal" not in back.attrs


def test_csv(study_failed, tmp_path):
    path = study_failed.write_csv(tmp_path / "cases.csv")
    with open(path, newline="") as fh:
        rows = list(csv.reader(fh))
    assert len(rows) == 26
    params = [f.param for f in FACTORS]
    assert rows[0] == ["case", *(f"level_{p}" for p in params), *params, "response", "status", "error"]
    with open(path, newline="") as fh:
        recs = list(csv.DictReader(fh))
    ref = make_cases(l25(), failed=(7,))
    for rec, c in zip(recs, ref):
        assert int(rec["case"]) == c["case"]
        assert [int(rec[f"level_{p}"]) for p in params] == c["levels"]
        assert [float(rec[p]) for p in params] == [c["params"][p] for p in params]
        if c["status"] == "ok":
            assert float(rec["response"]) == c["response"] and rec["status"] == "ok" and rec["error"] == ""
        else:
            assert rec["response"] == "" and rec["status"] == "failed" and rec["error"].startswith("RuntimeError")
    assert [p.name for p in tmp_path.iterdir()] == ["cases.csv"]


def test_invalid_records():
    cases = make_cases(l25())
    with pytest.raises(ValueError, match="duplicate"):
        analyse(cases + cases[:1], FACTORS)
    bad = make_cases(l25())
    bad[3]["levels"] = bad[3]["levels"][:5]
    with pytest.raises(ValueError, match="level indices"):
        analyse(bad, FACTORS)
    bad = make_cases(l25())
    bad[3]["levels"][0] = 6
    with pytest.raises(ValueError, match="outside"):
        analyse(bad, FACTORS)
    bad = make_cases(l25())
    bad[3]["params"]["K_px"] = 1.0
    with pytest.raises(ValueError, match="K_px"):
        analyse(bad, FACTORS)


@pytest.mark.slow
def test_plots(study_failed, tmp_path):
    from railsim.studies.plots import plot_box_plots, plot_level_means

    paths = [
        plot_box_plots(study_failed, tmp_path / "box_all.png", title="L25"),
        plot_box_plots(study_failed, tmp_path / "fig25.png", factors=["f_a", "C_u/C_s"]),
        plot_level_means(study_failed, tmp_path / "means.png"),
    ]
    for p in paths:
        data = p.read_bytes()
        assert data.startswith(b"\x89PNG") and len(data) > 5000
    with pytest.raises(KeyError):
        plot_box_plots(study_failed, tmp_path / "x.png", factors=["nope"])
