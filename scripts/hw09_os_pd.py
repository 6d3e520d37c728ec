"""The same as `acs hw9 ARGS`."""
import sys

from acs.cli import main

sys.exit(main(["hw9", *sys.argv[1:]]))
