"""The ``pushlab`` command line (:mod:`pushlab.cli.app`); each module registers its commands."""

from pushlab.cli import commands, dataset, demo, envelope, paper, report  # noqa: F401  (register their commands)
from pushlab.cli.app import app, main

__all__ = ["app", "main"]
