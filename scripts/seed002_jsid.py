"""Seed 002 (b)-(e): IRB1600 PD + g, quintic, inverse dynamics, 0.95 g (see acs/experiments/joint_control.py).

The same as `acs seed002_jsid ARGS`.
"""
import sys

from acs.cli import main

sys.exit(main(["seed002_jsid", *sys.argv[1:]]))
