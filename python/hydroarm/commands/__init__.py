"""Subcommands of the hydroarm CLI: one module each (see hydroarm.cli)."""
