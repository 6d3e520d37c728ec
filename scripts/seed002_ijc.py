import sys; from acs.cli import main  # noqa: E702  seed 002 (a)-(c): IRB1600 independent joint control vs PD + g (see acs/experiments/joint_control.py)
sys.exit(main(["seed002_ijc", *sys.argv[1:]]))
