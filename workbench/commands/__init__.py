"""Subcommands of the ``nao-workbench`` command line (one module each)."""
