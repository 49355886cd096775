"""The Python backend: a standalone NumPy module, a scalar ``math`` module, imported from the cache."""
