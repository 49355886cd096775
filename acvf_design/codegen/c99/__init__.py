"""The C99 backend: ``guidance.c``/``guidance.h``, no allocation, no mutable globals."""
