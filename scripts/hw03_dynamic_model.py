"""Homework 3: dynamic model B, C, g and the gravity table (see acs/experiments/dynamics.py).

The same as `acs hw3 ARGS`.
"""
import sys

from acs.cli import main

sys.exit(main(["hw3", *sys.argv[1:]]))
