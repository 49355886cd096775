"""The compiled kernels: batched closed-loop and array-evaluation C, built at run time and cached."""
