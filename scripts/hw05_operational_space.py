import sys; from acs.cli import main  # noqa: E702  homework 5: operational-space model (see acs/experiments/dynamics.py)
sys.exit(main(["hw5", *sys.argv[1:]]))
