"""Seed 001 4.1-4.2: RPR PD + g and inverse dynamics (see acs/experiments/joint_control.py).

The same as `acs seed001_joint ARGS`.
"""
import sys

from acs.cli import main

sys.exit(main(["seed001_joint", *sys.argv[1:]]))
