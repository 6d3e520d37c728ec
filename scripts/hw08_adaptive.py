import sys; from acs.cli import main  # noqa: E702  homework 8: adaptive control (Slotine-Li) (see acs/experiments/joint_control.py)
sys.exit(main(["hw8", *sys.argv[1:]]))
