"""The error classes of railsim and the exit status of each on the command line.

Every expected failure raises one of these classes (modelgen's own are
:mod:`modelgen.errors`), and only these map to the statuses below; any
other exception is an internal error (a bug, exit status 1, "rerun with
--debug").  Every expected failure is reported as one line,
``railsim <command>: error: <file/element/field>: <what is wrong and what to do>``,
with an exit status per class:

======  ==================  ===================================================
status  class               meaning
======  ==================  ===================================================
0                           success
2       :class:`UsageError`  a bad command-line argument
3       :class:`InputError`  a bad input file or value (spec, profile, params)
4       :class:`NumericalError`  the model has no answer (no equilibrium, a
                            blow-up, a wheelset past the flange)
5       build failure       the generated model did not compile
130     interrupted         SIGINT, SIGTERM or SIGHUP; what was complete is kept
======  ==================  ===================================================
"""

from __future__ import annotations

EXIT_OK = 0
EXIT_USAGE = 2
EXIT_INPUT = 3
EXIT_NUMERICAL = 4
EXIT_BUILD = 5
EXIT_INTERRUPTED = 130


class InputError(ValueError):
    """A bad input file or value; the message names the file, element and field."""


class UsageError(InputError):
    """A bad command-line argument (exit status 2)."""


class UnknownNameError(InputError, KeyError):
    """A name that the model or result does not have (a state, a parameter, a factor); also a ``KeyError``."""

    __str__ = ValueError.__str__  # the message as written, not quoted as a KeyError's


class NumericalError(RuntimeError):
    """The model has no answer for the input: no equilibrium, a blow-up, no hunting cycle."""


class ResultFileError(InputError):
    """A result file that cannot be read back: missing, truncated, corrupted, changed after it was written, or
    not a railsim result (exit status 3); the message names the file."""


def nearest_names(name: str, known, n: int = 3) -> list[str]:
    """The known names nearest to a misspelled ``name`` (up to ``n``, by :func:`difflib.get_close_matches`)."""
    import difflib

    return difflib.get_close_matches(name, list(known), n=n, cutoff=0.6)


def did_you_mean(name: str, known, n: int = 3) -> str:
    """``"did you mean K_sx1 or K_sx?"`` for a misspelled ``name`` (:func:`nearest_names`), "" when none is near."""
    near = nearest_names(name, known, n)
    return f"did you mean {' or '.join(near)}?" if near else ""


def unknown_parameter(name: str, known) -> str:
    """``unknown parameter 'K_sx1x' (did you mean K_sx1?; see `railsim info`)``: the message for a misspelled
    parameter, with the nearest known names (:func:`did_you_mean`)."""
    hint = did_you_mean(name, known)
    return f"unknown parameter {name!r} ({hint + '; ' if hint else ''}see `railsim info`)"
