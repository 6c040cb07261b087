"""``python -m pfollow.cli``: the command line (:func:`pfollow.cli.main`)."""

import sys

from .main import main

sys.exit(main())
