"""The package version, kept in one module so any module can read it without importing the package root."""

__version__ = "0.1.0"

__all__ = ["__version__"]
