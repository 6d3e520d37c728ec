import sys; from acs.cli import main  # noqa: E702  seed 001 4.1-4.2: RPR PD + g and inverse dynamics (see acs/experiments/joint_control.py)
sys.exit(main(["seed001_joint", *sys.argv[1:]]))
