"""The command line (``railsim <command>``) and the demo (``make demo``).

Owns: :mod:`~railsim.cli.main` (the parser, the shared vehicle options and
the commands simulate, info, contact, stability, critical-speed,
bifurcation), :mod:`~railsim.cli.unsteady` (the unsteady-load and Lyapunov
commands), :mod:`~railsim.cli.study` (``railsim study``),
:mod:`~railsim.cli.output_paths` (output paths checked before a run) and
:mod:`~railsim.cli.demo`.  km/h appear only here and in figures.
May import: every other package; nothing imports it.
"""
