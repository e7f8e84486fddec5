"""Combination frequencies of quasi-periodic signals (railsim.analysis.combinations)."""

from __future__ import annotations

import numpy as np
import pytest

from railsim.analysis import CombinationPeak, combination_peaks, harmonics, peak_frequency

F_A = 1.0  # forcing frequency [Hz]


def _signal(f_u, components, duration, *, fs=1000.0, noise=0.0, seed=0):
    """Σ A cos(2π (p f_u + q f_a) t + α) with random phases, a mean and white noise.

    Returns t [s], x, and the true (p, q, frequency [Hz], amplitude, phase [rad]) rows.
    """
    rng = np.random.default_rng(seed)
    t = np.arange(round(fs * duration)) / fs
    truth = []
    x = 0.7 + noise * rng.standard_normal(t.size)
    for p, q, amp in components:
        f = p * f_u + q * F_A
        phase = rng.uniform(-np.pi, np.pi)
        x += amp * np.cos(2 * np.pi * f * t + phase)
        truth.append((p, q, f, amp, phase))
    return t, x, truth


#: (p, q, amplitude) of the high-frequency case
HUNTING = [(1, 0, 1.0), (2, 0, 0.05), (0, 1, 0.2), (0, 2, 0.03), (1, -2, 0.04), (1, 1, 0.06), (2, -1, 0.02)]
F_U = 20.83  # [Hz], not commensurate with F_A over 40 s


@pytest.fixture(scope="module")
def hunting():
    return _signal(F_U, HUNTING, 40.0, noise=0.005, seed=3)


def _wrap(a):
    return (a + np.pi) % (2 * np.pi) - np.pi


def test_every_component_found_and_labelled(hunting):
    t, x, truth = hunting
    rows = combination_peaks(t, x, F_A)
    assert len(rows) == len(truth), [r.label for r in rows]  # nothing spurious above 1 % of the largest
    by_label = {(r.p, r.q): r for r in rows}
    for p, q, f, amp, phase in truth:
        r = by_label[(p, q)]
        assert abs(r.frequency - f) < 1e-3
        assert r.amplitude == pytest.approx(amp, rel=0.02)
        assert abs(_wrap(r.phase - phase)) < 0.05
    assert [r.amplitude for r in rows] == sorted((r.amplitude for r in rows), reverse=True)
    assert rows.f_self == pytest.approx(F_U, abs=1e-3)
    assert rows.resolution == pytest.approx(1 / 40.0)
    labels = {r.label for r in rows}
    assert {"f_u", "2f_u", "f_a", "2f_a", "f_u − 2f_a", "f_u + f_a", "2f_u − f_a"} == labels


def test_given_f_self_gives_the_same_labels(hunting):
    t, x, _ = hunting
    auto = combination_peaks(t, x, F_A)
    given = combination_peaks(t, x, F_A, f_self=F_U)
    assert given.f_self == F_U
    assert [(r.p, r.q) for r in given] == [(r.p, r.q) for r in auto]


def test_paper_like_low_frequencies():
    # f_u − f_a = 1.29 Hz lies 0.29 Hz (29 bins over 100 s) from f_a; amplitudes in metres
    comps = [(1, 0, 4e-3), (0, 1, 1.5e-3), (1, -1, 6e-4), (1, 1, 3e-4), (2, -1, 1e-4)]
    t, x, truth = _signal(2.29, comps, 100.0, fs=200.0, noise=2e-6, seed=7)
    rows = combination_peaks(t, x, F_A)
    assert rows.f_self == pytest.approx(2.29, abs=1e-4)
    assert sorted((r.p, r.q) for r in rows) == sorted((p, q) for p, q, *_ in truth)
    found = {r.label: r for r in rows}
    assert found["f_u − f_a"].frequency == pytest.approx(1.29, abs=1e-4)
    assert found["2f_u − f_a"].amplitude == pytest.approx(1e-4, rel=0.02)


def test_unmatched_peaks():
    # 0.71 Hz = 3f_a − f_u needs |q| = 3; 7.77 Hz is no combination of order <= 4 within 0.25/T
    t = np.arange(0, 50.0, 0.005)
    x = np.cos(2 * np.pi * 2.29 * t) + 0.2 * np.cos(2 * np.pi * 0.71 * t + 1.0) + 0.1 * np.cos(2 * np.pi * 7.77 * t)
    rows = combination_peaks(t, x, F_A, f_self=2.29, max_order=2)
    assert [(round(r.frequency, 3), r.p, r.q, r.label) for r in rows] == [
        (2.29, 1, 0, "f_u"),
        (0.71, None, None, "?"),
        (7.77, None, None, "?"),
    ]
    rows = combination_peaks(t, x, F_A)
    assert [(r.p, r.q) for r in rows] == [(1, 0), (-1, 3), (None, None)]


def test_folding_with_order_three():
    t = np.arange(0, 50.0, 0.005)
    x = np.cos(2 * np.pi * 2.29 * t) + 0.2 * np.cos(2 * np.pi * 0.71 * t + 1.0)
    rows = combination_peaks(t, x, F_A, max_order=3)
    folded = next(r for r in rows if abs(r.frequency - 0.71) < 1e-3)
    assert (folded.p, folded.q, folded.label) == (-1, 3, "3f_a − f_u")
    assert folded.as_dict() == {
        "frequency": folded.frequency,
        "amplitude": folded.amplitude,
        "phase": folded.phase,
        "p": -1,
        "q": 3,
        "label": "3f_a − f_u",
    }
    assert folded.amplitude == pytest.approx(0.2, rel=1e-3)
    assert folded.phase == pytest.approx(1.0, abs=1e-3)


def test_forcing_only_has_no_self_excited_frequency():
    t = np.arange(0, 30.0, 0.01)
    x = np.cos(2 * np.pi * t) + 0.1 * np.cos(4 * np.pi * t + 0.5) + 0.05 * np.cos(2 * np.pi * 5.5 * t)
    rows = combination_peaks(t, x, F_A)
    # 5.5 Hz is not a multiple of f_a, so it becomes f_u
    assert rows.f_self == pytest.approx(5.5, abs=1e-4)
    rows = combination_peaks(t, x - 0.05 * np.cos(2 * np.pi * 5.5 * t), F_A)
    assert rows.f_self is None
    assert [(r.p, r.q, r.label) for r in rows] == [(0, 1, "f_a"), (0, 2, "2f_a")]


def test_peak_frequency_between_bins():
    fs, n = 500.0, 5000  # bin width 0.1 Hz
    df = fs / n
    t = 3.0 + np.arange(n) / fs  # phase still referred to t = 0
    f0, a0, ph0 = 12.3 + 0.37 * df, 0.8, -2.1
    x = a0 * np.cos(2 * np.pi * f0 * t + ph0) + 5.0
    f, a, ph = peak_frequency(t, x, 12.3)
    assert abs(f - f0) < 1e-4 * df
    assert a == pytest.approx(a0, rel=1e-3)
    assert abs(_wrap(ph - ph0)) < 1e-3
    # the phase convention of harmonics
    a_ls, ph_ls = harmonics(t, x, [f])
    assert abs(_wrap(ph - ph_ls[0])) < 1e-3 and a_ls[0] == pytest.approx(a, rel=1e-3)
    # a guess two bins off with a wider search still finds it
    f2, _, _ = peak_frequency(t, x, 12.5, width=3 * df)
    assert abs(f2 - f0) < 1e-4 * df


def test_non_uniform_sampling_is_refused():
    t = np.sort(np.random.default_rng(0).uniform(0, 10, 2000))
    with pytest.raises(ValueError, match="uniformly sampled"):
        peak_frequency(t, np.cos(t), 1.0)
    with pytest.raises(ValueError, match="uniformly sampled"):
        combination_peaks(t, np.cos(t), F_A)


def test_label_text():
    def lab(p, q):
        return CombinationPeak(1.0, 1.0, 0.0, p, q).label

    assert lab(1, 0) == "f_u"
    assert lab(0, 3) == "3f_a"
    assert lab(1, -2) == "f_u − 2f_a"
    assert lab(2, 1) == "2f_u + f_a"
    assert lab(-1, 3) == "3f_a − f_u"
    assert lab(None, None) == "?"


def test_plot_writes_a_png(hunting, tmp_path):
    from railsim.plots.figures import plot_combination_spectrum

    t, x, _ = hunting
    rows = combination_peaks(t, x, F_A)
    ref = _signal(F_U, [(1, 0, 1.0), (2, 0, 0.05)], 40.0, noise=0.005, seed=4)
    path = plot_combination_spectrum(
        t, x, rows, tmp_path / "fig" / "spectrum.png", title="test", reference=(ref[0], ref[1], "steady")
    )
    assert path.is_file() and path.stat().st_size > 10_000
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_one_component_gives_one_peak():
    # half a bin off the grid the Hann side lobes (2.4 % at 2.5 bins, 0.8 % at 3.5) are far above this threshold
    t = np.arange(40000) / 1000.0
    x = np.cos(2 * np.pi * (20.0 + 0.5 / 40.0) * t) + 1e-7 * np.random.default_rng(5).standard_normal(t.size)
    rows = combination_peaks(t, x, F_A, threshold=1e-4)
    assert len(rows) == 1
    assert rows[0].frequency == pytest.approx(20.0125, abs=1e-6)
    assert rows.f_self == rows[0].frequency and rows[0].label == "f_u"
