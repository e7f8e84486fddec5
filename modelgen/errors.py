"""The error classes of modelgen: what a caller can expect to go wrong, importable without SymPy.

In: nothing.  Out: :class:`ModelInputError` (bad input: a spec, an
expression, a system, a parameter; the message is one line naming where),
:class:`UnknownNameError`, :class:`SpecError`, :class:`SpecWarning`, and :class:`BuildError` (the C
compiler or the cache failed) with :class:`StaleModelError`.  A command line
maps these to its exit statuses (railsim: :mod:`railsim.errors`); any other
exception is a bug.
"""

from __future__ import annotations


class ModelInputError(ValueError):
    """Bad input to modelgen (a spec, an expression, an ODE system); the message is one line naming where."""


class UnknownNameError(ModelInputError, KeyError):
    """A name a model does not have (a parameter, a state, a body); also a ``KeyError``."""

    __str__ = ValueError.__str__  # the message as written, not quoted as a KeyError's


class SpecError(ModelInputError):
    """A spec is invalid; the message is one line naming file, element and field."""


class SpecWarning(UserWarning):
    """A spec is valid but probably not what was meant (e.g. an unused parameter)."""


class BuildError(RuntimeError):
    """Compilation of a generated model failed (message holds the compiler output)."""


class StaleModelError(BuildError):
    """``generated/`` does not match what it was generated from: run ``make generate``."""
