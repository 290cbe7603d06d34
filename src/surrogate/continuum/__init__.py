"""Continuum references for the beam model: the finger as a plane-stress solid, a strip in 3D.

Validation only (scikit-fem, triangle, shapely): nothing in the FE core or the data factory
imports this package. `benchmarks/continuum.py` and `benchmarks/strip.py` print the comparisons.
"""
