"""One module per ``acvf`` command, each with ``register(app)``; :data:`acvf_design.commands.cli.COMMANDS` lists them.

Modules import heavy dependencies inside the command function; building the app reads only the law
registry (for ``--law``'s choices).
"""
