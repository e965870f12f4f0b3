"""Modal reduction of carbody models: eigen-solution, labels, sign rule, sampling, files.

Nothing here imports :mod:`fem`: FE models are consumed through their arrays and operators.
"""

from .analytical import euler_bernoulli_modes, free_free_roots
from .basis import ModalBasis
from .io import export_vtu, load_modal_basis, save_modal_basis
from .modes import EigenSolution, beam_modal_basis, solve_free_free
from .refine import RefinementStudy, fitted_rate, refinement_study

__all__ = [
    "EigenSolution",
    "ModalBasis",
    "RefinementStudy",
    "beam_modal_basis",
    "euler_bernoulli_modes",
    "export_vtu",
    "fitted_rate",
    "free_free_roots",
    "load_modal_basis",
    "refinement_study",
    "save_modal_basis",
    "solve_free_free",
]
