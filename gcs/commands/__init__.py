"""Subcommands of `gcs`, one module each; see `gcs.cli`."""
