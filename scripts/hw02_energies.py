"""Homework 2: energies (see acs/experiments/dynamics.py).

The same as `acs hw2 ARGS`.
"""
import sys

from acs.cli import main

sys.exit(main(["hw2", *sys.argv[1:]]))
