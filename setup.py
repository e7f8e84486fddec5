"""Build of the shipped vehicle: compiles generated/ (no SymPy needed)."""

import sys
from pathlib import Path

from Cython.Build import cythonize
from setuptools import Extension, setup

sys.path.insert(0, str(Path(__file__).resolve().parent))
from modelgen.flags import COMPILE_ARGS, LINK_ARGS  # noqa: E402

vehicle = Extension(
    "railsim._paper_vehicle",
    sources=["generated/paper_vehicle.pyx"],
    include_dirs=["generated"],
    extra_compile_args=list(COMPILE_ARGS),
    extra_link_args=list(LINK_ARGS),
)

setup(ext_modules=cythonize([vehicle], language_level=3, quiet=True))
