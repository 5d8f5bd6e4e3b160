"""python -m armtwin: the command line."""

from armtwin.cli.main import main

main()
