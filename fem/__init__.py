"""Carbody finite-element models (scikit-fem): geometry and properties in, sparse K and M out."""

from .beam import Beam, BeamModel, BeamSegment, LumpedMass, assemble_beam

__all__ = ["Beam", "BeamModel", "BeamSegment", "LumpedMass", "assemble_beam"]
