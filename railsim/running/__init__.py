"""Running a simulation and its result: time integration of any compiled model, single runs and ensembles.

Owns: :mod:`~railsim.running.simulate` (the entry point),
:mod:`~railsim.running.integrators` (RK4, DOPRI5 and SciPy backends, bounds
on states), :mod:`~railsim.running.ensemble` (many trajectories in one C
call), :mod:`~railsim.running.result` (the result, its file and measures)
and :mod:`~railsim.running.vehicle_checks` (the vehicle's flange stop).
May import: :mod:`railsim.model`, :mod:`railsim.analysis` (signal measures of
a result) and the shared modules.
"""
