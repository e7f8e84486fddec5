"""Parameter studies: designs, execution on a local pool or Dask, resumable storage, analysis.

- :mod:`railsim.studies.design`: orthogonal arrays over GF(p) (the paper's L25) and full factorials.
- :mod:`railsim.studies.spec`: the TOML study file, its cases and fingerprint.
- :mod:`railsim.studies.responses`: one case's response, computed on a worker.
- :mod:`railsim.studies.store`: the output directory, one atomic JSON file per finished case.
- :mod:`railsim.studies.runner`: the pending cases on a local pool or a Dask cluster.
- :mod:`railsim.studies.analysis`, :mod:`railsim.studies.plots`, :mod:`railsim.studies.report`: level
  statistics, range analysis, variation range, box plots, NetCDF and CSV.
"""

from railsim.studies.analysis import Factor, StudyAnalysis, analyse
from railsim.studies.design import design_matrix, full_factorial, is_orthogonal, orthogonal_array
from railsim.studies.runner import StudyRun, run_study
from railsim.studies.spec import PAPER_L25, StudyError, StudySpec, load_study

__all__ = [
    "PAPER_L25",
    "Factor",
    "StudyAnalysis",
    "StudyError",
    "StudyRun",
    "StudySpec",
    "analyse",
    "design_matrix",
    "full_factorial",
    "is_orthogonal",
    "load_study",
    "orthogonal_array",
    "run_study",
]
