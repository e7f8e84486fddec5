"""Analyses of compiled models and their responses.

- :mod:`railsim.analysis.signals`: spectra and harmonic components of time histories.
- :mod:`railsim.analysis.flow`: the flow with its derivatives from the variational equations in C.
- :mod:`railsim.analysis.periodic`: periodic orbits by shooting, Floquet multipliers, continuation.
- :mod:`railsim.analysis.lyapunov`: Lyapunov spectra by Benettin's method on the variational equations.
- :mod:`railsim.analysis.combinations`: spectral peaks of quasi-periodic responses labelled p·f_u + q·f_a.
- :mod:`railsim.analysis.vibration_forms`: vibration forms (amplitude and phase of every DOF) at one frequency.
- :mod:`railsim.analysis.timeseries_lyapunov`: Lyapunov exponents from one recorded time series (BBA, Fig. 15).
"""

from railsim.analysis.combinations import CombinationPeak, combination_peaks, peak_frequency
from railsim.analysis.flow import FlowDerivative, FlowError, TangentFlow
from railsim.analysis.lyapunov import LyapunovSpectrum, lyapunov_spectrum, trace_mean
from railsim.analysis.periodic import (
    Bifurcation,
    ContinuationError,
    PeriodicBranch,
    PeriodicOrbit,
    continue_periodic_orbits,
    estimate_period,
    find_periodic_orbit,
)
from railsim.analysis.signals import crossing_frequency, dominant_frequency, harmonics, spectrum
from railsim.analysis.timeseries_lyapunov import (
    SeriesLyapunov,
    convergence,
    delay_embedding,
    lyapunov_from_series,
    mutual_information_lag,
)
from railsim.analysis.vibration_forms import (
    FormComparison,
    FormComparisonRow,
    SteadyUnsteadyForms,
    VibrationForm,
    compare_forms,
    format_comparison,
    modal_assurance,
    steady_unsteady_forms,
    vibration_form,
)

__all__ = [
    "SeriesLyapunov",
    "convergence",
    "delay_embedding",
    "lyapunov_from_series",
    "mutual_information_lag",
    "LyapunovSpectrum",
    "lyapunov_spectrum",
    "trace_mean",
    "Bifurcation",
    "CombinationPeak",
    "ContinuationError",
    "FlowDerivative",
    "FlowError",
    "FormComparison",
    "FormComparisonRow",
    "PeriodicBranch",
    "PeriodicOrbit",
    "SteadyUnsteadyForms",
    "TangentFlow",
    "VibrationForm",
    "combination_peaks",
    "compare_forms",
    "continue_periodic_orbits",
    "crossing_frequency",
    "dominant_frequency",
    "estimate_period",
    "find_periodic_orbit",
    "format_comparison",
    "harmonics",
    "modal_assurance",
    "peak_frequency",
    "spectrum",
    "steady_unsteady_forms",
    "vibration_form",
]
