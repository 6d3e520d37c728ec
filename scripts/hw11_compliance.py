import sys; from acs.cli import main  # noqa: E702
sys.exit(main(["hw11", *sys.argv[1:]]))
