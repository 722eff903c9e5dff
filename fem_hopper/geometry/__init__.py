"""Geometry of hopper cross-sections: analytic shapes, outlines, gmsh meshes."""
from .shapes import Cone, Nozzle, PNorm, PolarShape, Shape, make_shape

__all__ = ["Shape", "Cone", "PNorm", "Nozzle", "PolarShape", "make_shape"]
