"""The same as `acs seed002_ts_pd ARGS`."""
import sys

from acs.cli import main

sys.exit(main(["seed002_ts_pd", *sys.argv[1:]]))
