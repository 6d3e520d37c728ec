"""Seed 002 (a)-(c): IRB1600 independent joint control vs PD + g (see acs/experiments/joint_control.py).

The same as `acs seed002_ijc ARGS`.
"""
import sys

from acs.cli import main

sys.exit(main(["seed002_ijc", *sys.argv[1:]]))
