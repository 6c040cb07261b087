"""``python -m pfollow.cli``: the command line (:func:`pfollow.cli.entry`)."""

import sys

from .main import entry

sys.exit(entry())
