import sys; from acs.cli import main  # noqa: E702  homework 6: joint-space PD with / without gravity compensation (see acs/experiments/joint_control.py)
sys.exit(main(["hw6", *sys.argv[1:]]))
