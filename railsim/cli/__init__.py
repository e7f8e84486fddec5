"""The command line (``railsim <command>``) and the demo (``make demo``).

Owns: :mod:`~railsim.cli.main` (the parser and the dispatch),
:mod:`~railsim.cli.common` (what every command shares: the vehicle options,
parameter sources, loading, checks, JSON, exit statuses), one module per
command (:mod:`~railsim.cli.info`, :mod:`~railsim.cli.simulate`,
:mod:`~railsim.cli.contact`, :mod:`~railsim.cli.stability`,
:mod:`~railsim.cli.critical` for critical-speed and bifurcation,
:mod:`~railsim.cli.unsteady` for their unsteady-load forms and lyapunov,
:mod:`~railsim.cli.study`), :mod:`~railsim.cli.output_paths` (output paths
checked before a run) and :mod:`~railsim.cli.demo`.  km/h appear only here
and in figures.  Commands import :mod:`~railsim.cli.common`, never each other
(but critical-speed and bifurcation hand their unsteady forms to
:mod:`~railsim.cli.unsteady`); :mod:`~railsim.cli.main` imports them all.
May import: every other package; nothing imports it.
"""
