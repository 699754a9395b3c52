"""The ``edtsim`` subcommands: one module per command, each with ``register(subparsers)``;
:mod:`edtsim.cli` discovers them, so adding a module adds a command.
"""
