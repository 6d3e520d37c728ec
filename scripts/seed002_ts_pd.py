import sys; from acs.cli import main  # noqa: E702
sys.exit(main(["seed002_ts_pd", *sys.argv[1:]]))
