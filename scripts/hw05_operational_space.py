"""Homework 5: operational-space model (see acs/experiments/dynamics.py).

The same as `acs hw5 ARGS`.
"""
import sys

from acs.cli import main

sys.exit(main(["hw5", *sys.argv[1:]]))
