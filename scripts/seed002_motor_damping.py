"""The same as `acs seed002_motor_damping ARGS`."""
import sys

from acs.cli import main

sys.exit(main(["seed002_motor_damping", *sys.argv[1:]]))
