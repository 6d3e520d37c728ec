"""The same as `acs hw12 ARGS`."""
import sys

from acs.cli import main

sys.exit(main(["hw12", *sys.argv[1:]]))
