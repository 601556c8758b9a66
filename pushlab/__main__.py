"""``python -m pushlab`` runs the CLI."""

from pushlab.cli import main

main()
