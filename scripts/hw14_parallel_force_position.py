"""The same as `acs hw14 ARGS`."""
import sys

from acs.cli import main

sys.exit(main(["hw14", *sys.argv[1:]]))
