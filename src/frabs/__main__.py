"""``python -m frabs`` runs the command line."""

from frabs.cli import main

main()
