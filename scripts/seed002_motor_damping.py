import sys; from acs.cli import main  # noqa: E702
sys.exit(main(["seed002_motor_damping", *sys.argv[1:]]))
