"""The same as `acs seed001_os_pd ARGS`."""
import sys

from acs.cli import main

sys.exit(main(["seed001_os_pd", *sys.argv[1:]]))
