"""``python -m manipulator_fd.campaign CAMPAIGN.toml [options]``: an alias of ``manipulator-fd
campaign`` (``manipulator_fd.cli.campaign``; its options: ``manipulator-fd campaign --help``)."""

if __name__ == "__main__":
    import sys

    from manipulator_fd.cli import main
    raise SystemExit(main(["campaign", *sys.argv[1:]]))
