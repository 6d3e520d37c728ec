"""Homework 1: kinematics (see acs/experiments/kinematics.py).

The same as `acs hw1 ARGS`.
"""
import sys

from acs.cli import main

sys.exit(main(["hw1", *sys.argv[1:]]))
