"""modelgen: from a force-diagram spec to compiled simulation code.

Stages (one module each): :mod:`modelgen.expr` (restricted expression
grammar), :mod:`modelgen.spec` (TOML topology specs), :mod:`modelgen.derive`
and :mod:`modelgen.contact` (small-angle Newton–Euler derivation),
:mod:`modelgen.system` (explicit system, forward-mode Jacobian),
:mod:`modelgen.ccode` and :mod:`modelgen.cython_code` (C and Cython text),
:mod:`modelgen.build` (compile and cache), :mod:`modelgen.model` (the
Python face), :mod:`modelgen.document` (equations document) and
:mod:`modelgen.generated` (the shipped vehicle in ``generated/``).

``modelgen.build_ode`` is imported lazily so that loading a compiled model
does not import SymPy.
"""

from __future__ import annotations

__all__ = ["build_ode"]
__version__ = "0.1.0"


def __getattr__(name: str):
    if name == "build_ode":
        from modelgen.ode import build_ode

        return build_ode
    raise AttributeError(f"module 'modelgen' has no attribute {name!r}")
