import sys; from acs.cli import main  # noqa: E702  homework 3: dynamic model B, C, g and the gravity table (see acs/experiments/dynamics.py)
sys.exit(main(["hw3", *sys.argv[1:]]))
