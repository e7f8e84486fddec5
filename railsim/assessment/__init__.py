"""Assessment of a run against the criteria engineers sign: running safety (Y/Q, ΣY, ΔQ/Q0).

Owns: :mod:`~railsim.assessment.safety`; the standards' assessments
(EN 14363, EN 12299, EN 14067-6) grow here.
May import: :mod:`railsim.running`, :mod:`railsim.model` and the shared modules.
"""
