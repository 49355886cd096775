"""One module per ``acvf`` command; each defines ``ORDER`` (its place in ``--help``) and ``register(app)``.

Modules import heavy dependencies inside the command function, so ``acvf --help`` stays fast.
"""
