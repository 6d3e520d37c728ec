import sys; from acs.cli import main  # noqa: E702  homework 7: joint-space inverse dynamics (see acs/experiments/joint_control.py)
sys.exit(main(["hw7", *sys.argv[1:]]))
