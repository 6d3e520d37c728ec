import sys; from acs.cli import main  # noqa: E702  homework 2: energies (see acs/experiments/dynamics.py)
sys.exit(main(["hw2", *sys.argv[1:]]))
