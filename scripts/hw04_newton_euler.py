"""Homework 4: Newton-Euler vs Lagrangian torques (see acs/experiments/dynamics.py).

The same as `acs hw4 ARGS`.
"""
import sys

from acs.cli import main

sys.exit(main(["hw4", *sys.argv[1:]]))
