import sys; from acs.cli import main  # noqa: E702
sys.exit(main(["seed001_os_pd", *sys.argv[1:]]))
