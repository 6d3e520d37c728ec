"""Homework 8: adaptive control (Slotine-Li) (see acs/experiments/joint_control.py).

The same as `acs hw8 ARGS`.
"""
import sys

from acs.cli import main

sys.exit(main(["hw8", *sys.argv[1:]]))
