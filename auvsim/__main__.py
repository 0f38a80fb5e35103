"""``python -m auvsim`` and the ``auvsim`` command (pyproject's console script): the command line, with a
Ctrl-C during its imports ending in one line (auvsim.interrupts takes over once they are done)."""

import sys


def run():
    """Import the command line and run it; exit status 130 for a Ctrl-C before its handlers are installed."""
    try:
        from .commands.cli import main
    except KeyboardInterrupt:
        print("auvsim: interrupted (Ctrl-C)", file=sys.stderr)
        return 130
    return main()


if __name__ == "__main__":
    sys.exit(run())
