"""Command line and demo of the granular-rheology toolkit.

This package sits above ``constitutive``, ``fmu_build`` and ``continuum``: it may import all
three, none of them imports it.
"""

from constitutive import __version__

__all__ = ["__version__"]
