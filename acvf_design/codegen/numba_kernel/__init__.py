"""The batched closed-loop kernel as numba code (measured against the C kernel by ``acvf bench``)."""
