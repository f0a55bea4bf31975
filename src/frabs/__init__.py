"""frabs: road friction-aware anti-lock braking.

A vehicle simulator (double-track model, Pacejka '96 tires), model-structured
neural networks that learn the longitudinal dynamics per road, online road
friction estimation by model selection (WTA, MSPRT) and a four-state ABS that
adapts its parameters to the estimated road.

``import frabs`` is light on purpose: torch, dask and matplotlib are imported
only by the modules that use them.
"""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("frabs")
except PackageNotFoundError:  # running from a source tree without installation
    __version__ = "0.0.0+unknown"

__all__ = ["__version__"]
