"""Constitutive laws of dense granular flows with three time scales.

The toy-model laws of Coquand, Kranz & Sperl, "Granular rheology: a tale of three time scales":
``mu(I, Wi)`` (eqmu3) for dry grains and ``mu(J, Wi)`` (eqReferee) for suspensions, the
dimensionless numbers, the two- and three-time-scale stress and pressure, a schematic
mode-coupling solver (:mod:`constitutive.mct`) and the calibration of the law.
"""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("granular-rheology")
except PackageNotFoundError:  # pragma: no cover - running from a source tree without install
    __version__ = "0+unknown"

__all__ = ["__version__"]
