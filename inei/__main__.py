"""The ``inei`` command (and ``python -m inei``): the CLI with its start-up and signals handled.

:func:`main` sets its handlers before it imports anything heavy, so a Ctrl-C while Python
loads typer, numba and the kernels still ends with one line and exit status 130, and
SIGTERM leaves through the same ``finally`` blocks as an exception (so no temporary file
is left behind), with one line and exit status 143. Inside a command, :func:`inei.cli.guarded`
reports everything else.
"""
import signal
import sys

EXIT_INTERRUPTED = 128 + signal.SIGINT     # 130, what a shell reports for Ctrl-C
EXIT_TERMINATED = 128 + signal.SIGTERM     # 143


class Terminated(SystemExit):
    """SIGTERM, raised in the main thread: it unwinds like an exception and exits with 143."""


def _raise_terminated(signal_number, frame):
    raise Terminated(EXIT_TERMINATED)


def main():
    """Run the command line; Ctrl-C or SIGTERM at any moment gives one line and 130 or 143."""
    try:
        signal.signal(signal.SIGTERM, _raise_terminated)
        from .cli import app

        app()
    except KeyboardInterrupt:
        sys.stderr.write("inei: interrupted\n")
        sys.exit(EXIT_INTERRUPTED)
    except Terminated:
        sys.stderr.write("inei: terminated\n")
        raise
    except SystemExit as leaving:
        if leaving.code == EXIT_INTERRUPTED and _typer_caught_ctrl_c(leaving):
            sys.stderr.write("inei: interrupted\n")
        raise


def _typer_caught_ctrl_c(leaving: SystemExit) -> bool:
    """True when typer turned a Ctrl-C outside a command (while it builds or closes one) into status 130.

    It does so silently; inside a command :func:`inei.cli.guarded` has already said so.
    """
    converted = leaving.__context__
    return converted is not None and isinstance(converted.__cause__, KeyboardInterrupt)


if __name__ == "__main__":  # pragma: no cover
    main()
