"""Figures (matplotlib, Agg backend) of every analysis: time histories, sections, spectra, diagrams.

Owns: :mod:`~railsim.plots.figures` (the paper's figure types and the
stability, bifurcation and vibration-form figures) and
:mod:`~railsim.plots.simulation` (the figures of one simulation run).
May import: everything below it (:mod:`railsim.stability`,
:mod:`railsim.running`, :mod:`railsim.analysis`, :mod:`railsim.model`, the
shared modules); nothing imports it but :mod:`railsim.studies` and
:mod:`railsim.cli`.
"""
