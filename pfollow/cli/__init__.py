"""The ``pfollow`` command line, the top of the house: the entry point (:mod:`.main`), its
parser (:mod:`.parser`) and every command, a module per family, each command's parser beside
its handler (:mod:`.run`, :mod:`.recordings`, :mod:`.identification`, :mod:`.study`,
:mod:`.export`, :mod:`.robot`)."""

from .main import entry, main

__all__ = ["entry", "main"]
