"""``python -m pfollow``: the command line (:func:`pfollow.cli.entry`)."""

import sys

from .cli import entry

if __name__ == "__main__":
    sys.exit(entry())
