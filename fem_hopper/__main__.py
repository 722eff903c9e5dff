"""``python -m fem_hopper`` and the ``fem-hopper`` script (:func:`entry`)."""

import sys

#: Exit status of an interrupted command (128 + SIGINT, as a shell reports Ctrl-C).
EXIT_INTERRUPTED = 130


#: Exit status of bad input, including a missing required module.
EXIT_FAILURE = 2


def entry():
    """Run :func:`fem_hopper.cli.main`; a Ctrl-C while it loads is one line, exit 130.

    ``main`` turns an interrupt of a command into one line itself; this covers the
    moment before it runs (importing the command line), which printed a
    ``KeyboardInterrupt`` traceback.  A missing required module (numpy, scipy,
    matplotlib) is one line naming it and ``make setup``, exit 2, before the command
    line (which needs them) is imported.
    """
    try:
        from ._dependencies import check_dependencies

        try:
            check_dependencies()
        except ImportError as exc:
            print(f"fem-hopper: error: {exc}", file=sys.stderr, flush=True)
            return EXIT_FAILURE
        from .cli import main

        return main()
    except KeyboardInterrupt:
        print("fem-hopper: error: interrupted", file=sys.stderr, flush=True)
        return EXIT_INTERRUPTED


if __name__ == "__main__":
    sys.exit(entry())
