"""``python -m pfollow``: the command line (:func:`pfollow.cli.main`)."""

import sys

from .cli import main

if __name__ == "__main__":
    sys.exit(main())
