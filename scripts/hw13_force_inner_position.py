"""The same as `acs hw13 ARGS`."""
import sys

from acs.cli import main

sys.exit(main(["hw13", *sys.argv[1:]]))
