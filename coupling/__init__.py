"""Vertical vehicle–equipment model in modal coordinates.

Only a :class:`reduction.ModalBasis` comes in from the carbody side; nothing here imports
:mod:`fem` or scikit-fem.
"""

from .assembly import VehicleModel, assemble
from .eigen import DampedModes, damped_modes
from .filtering import filter_frequencies
from .frf import Extremum, FrequencyResponse, displacement_response, frequency_response, wheelset_response
from .mounts import KelvinVoigt, Mount, Rigid, ThreeElement
from .statespace import StateSpace
from .vehicle import Bogie, Carbody, Equipment, Suspension, Vehicle

__all__ = [
    "Bogie",
    "Carbody",
    "DampedModes",
    "Equipment",
    "Extremum",
    "FrequencyResponse",
    "KelvinVoigt",
    "Mount",
    "Rigid",
    "StateSpace",
    "Suspension",
    "ThreeElement",
    "Vehicle",
    "VehicleModel",
    "assemble",
    "damped_modes",
    "displacement_response",
    "filter_frequencies",
    "frequency_response",
    "wheelset_response",
]
