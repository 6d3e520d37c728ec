"""Homework 6: joint-space PD with / without gravity compensation (see acs/experiments/joint_control.py).

The same as `acs hw6 ARGS`.
"""
import sys

from acs.cli import main

sys.exit(main(["hw6", *sys.argv[1:]]))
