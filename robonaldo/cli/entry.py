"""The ``robonaldo`` console script: the CLI behind a guard, so that Ctrl-C at any moment (while the command is
still importing or building, before a command installs its own handler) ends it with one line and status 130,
not a traceback. A training run that has started saves a checkpoint on SIGINT itself (``robonaldo.learn.train``)."""

import sys


def main() -> None:
    try:
        from robonaldo.cli.commands import main as cli_main

        cli_main()
    except KeyboardInterrupt:
        print("interrupted (Ctrl-C)", file=sys.stderr)
        sys.exit(130)
