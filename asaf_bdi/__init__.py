"""asaf-bdi: the Adaptive Self-Awareness Framework as a formal BDI agent framework."""

__version__ = "0.1.0"
