"""``python -m pfollow``: the command line (:func:`pfollow.io.cli.main`)."""

import sys

from .io.cli import main

if __name__ == "__main__":
    sys.exit(main())
