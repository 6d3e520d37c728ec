"""Homework 7: joint-space inverse dynamics (see acs/experiments/joint_control.py).

The same as `acs hw7 ARGS`.
"""
import sys

from acs.cli import main

sys.exit(main(["hw7", *sys.argv[1:]]))
