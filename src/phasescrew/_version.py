"""phasescrew's version: the one source, read by setuptools (``[tool.setuptools.dynamic]`` in pyproject.toml)."""

from __future__ import annotations

__all__ = ["__version__"]

__version__ = "0.1.0"
