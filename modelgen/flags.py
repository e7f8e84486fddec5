"""Compiler flags of every compiled model (importable without SymPy, e.g. by setup.py).

-O2 and no -ffast-math: fast-math would change the floating-point
environment (FTZ/DAZ) of the whole process; -fno-math-errno lets sqrt
compile to one instruction without changing any result; -pthread for the
runtime's ensemble integrators (threads over trajectories).
"""

COMPILE_ARGS: tuple[str, ...] = (
    "-O2",
    "-g0",
    "-std=gnu99",
    "-fno-fast-math",
    "-fno-math-errno",
    "-Wno-unused-function",
    "-Wno-unused-variable",
    "-pthread",
)

#: Linker flags of every compiled model.
LINK_ARGS: tuple[str, ...] = ("-pthread",)

#: Statements per generated C function before it is split (compile time grows super-linearly with length).
DEFAULT_CHUNK = 1000
