"""The same as `acs hw11 ARGS`."""
import sys

from acs.cli import main

sys.exit(main(["hw11", *sys.argv[1:]]))
