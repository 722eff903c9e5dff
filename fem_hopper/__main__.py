"""``python -m fem_hopper`` and the ``fem-hopper`` script (:func:`entry`)."""

import sys

#: Exit status of an interrupted command (128 + SIGINT, as a shell reports Ctrl-C).
EXIT_INTERRUPTED = 130


def entry():
    """Run :func:`fem_hopper.cli.main`; a Ctrl-C while it loads is one line, exit 130.

    ``main`` turns an interrupt of a command into one line itself; this covers the
    moment before it runs (importing the command line), which printed a
    ``KeyboardInterrupt`` traceback.
    """
    try:
        from .cli import main

        return main()
    except KeyboardInterrupt:
        print("fem-hopper: error: interrupted", file=sys.stderr, flush=True)
        return EXIT_INTERRUPTED


if __name__ == "__main__":
    sys.exit(entry())
