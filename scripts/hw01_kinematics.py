import sys; from acs.cli import main  # noqa: E702  homework 1: kinematics (see acs/experiments/kinematics.py)
sys.exit(main(["hw1", *sys.argv[1:]]))
