"""``python -m pfollow.cli``: the command line (:func:`pfollow.cli.entry`)."""

import sys

from . import entry

sys.exit(entry())
