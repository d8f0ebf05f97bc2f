"""Entry (A) / exit (C) detectors for the double impact, and their plugin registry.

>>> from bearingdx.detectors import get_detector, DetectionContext
>>> det = get_detector("robust")            # doctest: +SKIP
>>> hits = det.detect(x, fs, DetectionContext.create(bearing, rpm))   # doctest: +SKIP
"""

from ._dsp import onset_lead
from .base import (
    DetectionContext,
    Detections,
    Detector,
    DetectorBase,
    Parameter,
    resolve_parameters,
)
from .registry import (
    DEFAULT_DETECTOR,
    ENTRY_POINT_GROUP,
    Registry,
    default_registry,
    discover,
    get_detector,
    user_plugin_dir,
)

__all__ = [
    "DEFAULT_DETECTOR", "ENTRY_POINT_GROUP", "DetectionContext", "Detections", "Detector",
    "DetectorBase", "Parameter", "Registry", "default_registry", "discover", "get_detector",
    "onset_lead", "resolve_parameters", "user_plugin_dir",
]
