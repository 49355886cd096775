"""The CasADi backend: the program as a ``casadi.Function`` built from the symbolic tree."""
