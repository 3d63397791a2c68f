"""The ``robonaldo`` console script: the CLI behind a guard, so that Ctrl-C at any moment (while the command is
still importing or building, before a command installs its own handler) ends it with one line and status 130,
not a traceback. A training run that has started saves a checkpoint on SIGINT itself (``robonaldo.learn.train``)."""

import os
import signal
import sys

INTERRUPTED = "interrupted (Ctrl-C)"


def in_import(frame) -> bool:
    """Whether ``frame`` runs inside an import (a module's top level, or a C extension loading)."""
    while frame is not None:
        if frame.f_code.co_filename.startswith("<frozen importlib"):
            return True
        frame = frame.f_back
    return False


def on_ctrl_c(signum, frame) -> None:
    """Python's own SIGINT handler (KeyboardInterrupt), except inside an import: there it ends the process at once.
    An import cut by an exception can leave a C extension half loaded, so that the next import of it fails
    ("cannot load module more than once per process"), or meet a library's bare ``except`` that swallows the
    signal. Nothing is lost by leaving at once: file writes hold the signal until they end
    (``jsonio.signals_deferred``)."""
    if not in_import(frame):
        raise KeyboardInterrupt
    sys.stdout.flush()
    print(INTERRUPTED, file=sys.stderr, flush=True)
    os._exit(128 + signum)


def main() -> None:
    before = signal.signal(signal.SIGINT, on_ctrl_c)
    try:
        from robonaldo.cli.commands import main as cli_main

        cli_main()
    except KeyboardInterrupt:
        print(INTERRUPTED, file=sys.stderr)
        sys.exit(130)
    finally:
        signal.signal(signal.SIGINT, before)
