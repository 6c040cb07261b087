"""The ``pfollow`` command line, the top of the house: the entry point (:mod:`.main`), its
parser (:mod:`.parser`) and the commands that live beside it (:mod:`.commands`); each other
command lives with what it drives (export/, study/, io/identify.py, io/excite.py)."""

from .main import main

__all__ = ["main"]
