"""The same as `acs hw10 ARGS`."""
import sys

from acs.cli import main

sys.exit(main(["hw10", *sys.argv[1:]]))
