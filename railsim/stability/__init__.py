"""Equilibrium, stability and the critical speeds of the vehicle (or of any compiled model).

Owns: :mod:`~railsim.stability.equilibrium` (the static equilibrium),
:mod:`~railsim.stability.linearisation` (honest linearisation at contact
jumps), :mod:`~railsim.stability.linear` (eigenvalues, eigenvalue sweeps, the
linear critical speed), :mod:`~railsim.stability.report` (the
``railsim stability`` report), :mod:`~railsim.stability.attractors` (what a
trajectory settles on), :mod:`~railsim.stability.hunting` (hunting followed
by an ensemble), :mod:`~railsim.stability.critical` (the nonlinear critical
speed) with :mod:`~railsim.stability.critical_report`,
:mod:`~railsim.stability.bifurcation` (the bifurcation diagram) and
:mod:`~railsim.stability.unsteady` (under unsteady aerodynamic loads).
May import: :mod:`railsim.running`, :mod:`railsim.analysis`,
:mod:`railsim.model` and the shared modules.

The linear analyses of any model are importable from here
(``railsim.stability.eigen_sweep``, ``railsim.stability.critical_value``).
"""

from railsim.stability.linear import (
    EigenPoint,
    EigenSweep,
    NoCrossingError,
    critical_value,
    eigen_analysis,
    eigen_sweep,
    linear_critical_speed,
)

__all__ = [
    "EigenPoint",
    "EigenSweep",
    "NoCrossingError",
    "critical_value",
    "eigen_analysis",
    "eigen_sweep",
    "linear_critical_speed",
]
