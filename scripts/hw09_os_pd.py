import sys; from acs.cli import main  # noqa: E702
sys.exit(main(["hw9", *sys.argv[1:]]))
