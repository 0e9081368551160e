"""antenna-drake: models, analyses and controls a 6-UPS Stewart-platform antenna mount, on Drake."""

__version__ = "0.1.0"
