"""The same as `acs seed002_ts_equivalence ARGS`."""
import sys

from acs.cli import main

sys.exit(main(["seed002_ts_equivalence", *sys.argv[1:]]))
