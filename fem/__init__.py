"""Carbody finite-element models (scikit-fem): geometry and properties in, sparse K and M out."""

from .beam import Beam, BeamModel, BeamSegment, LumpedMass, assemble_beam
from .timoshenko import TimoshenkoModel, TimoshenkoSegment, assemble_timoshenko, timoshenko_uniform

__all__ = [
    "Beam",
    "BeamModel",
    "BeamSegment",
    "LumpedMass",
    "TimoshenkoModel",
    "TimoshenkoSegment",
    "assemble_beam",
    "assemble_timoshenko",
    "timoshenko_uniform",
]
