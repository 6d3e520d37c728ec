import sys; from acs.cli import main  # noqa: E702  homework 4: Newton-Euler vs Lagrangian torques (see acs/experiments/dynamics.py)
sys.exit(main(["hw4", *sys.argv[1:]]))
