"""``python -m limmt`` and the ``limmt`` console script.

Importing the command line takes a while (Click, Rich, numpy, ...), and Ctrl-C in that time would print a
``KeyboardInterrupt`` traceback: so this module imports only :mod:`limmt.errors` before :func:`main` is inside its
``try``, and the command line is imported there. Once a command runs, the root group says the same on Ctrl-C.
"""

from __future__ import annotations

import sys

from limmt.errors import INTERRUPTED


def main() -> None:
    """Run the ``limmt`` command line; Ctrl-C while it starts exits 130 with the one line a command prints."""
    try:
        from limmt.cli import main as run

        run()
    except KeyboardInterrupt:
        print(INTERRUPTED, file=sys.stderr)
        sys.exit(130)


if __name__ == "__main__":
    main()
