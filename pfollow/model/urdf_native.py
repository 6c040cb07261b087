"""Pinocchio's URDF parsing with its native messages captured.

urdfdom (C++) prints its errors and warnings straight to the process's stderr ("Error: Failed
to find root link ... at line 274 in .../model.cpp") before Pinocchio raises a ValueError
that only says the file "does not contain a valid URDF model". Here the native output is
captured (file descriptor 2 redirected for the time of the call) and its reason put into the
one error pfollow reports; on success, its warnings become pfollow warnings.
"""

from __future__ import annotations

import os
import sys
import tempfile
import warnings
from collections.abc import Callable
from typing import TypeVar

from ..exceptions import ModelError, PfollowWarning

__all__ = ["NativeWarning", "native_call"]

T = TypeVar("T")


class NativeWarning(PfollowWarning):
    """A message urdfdom printed while parsing a URDF that Pinocchio then accepted."""


def native_call(what: str, call: Callable[[], T]) -> T:
    """``call()`` with stderr captured at the file-descriptor level. A ValueError or
    RuntimeError becomes :class:`ModelError` ``"{what}: {its reason}"``, the reason being the
    native messages (the source locations dropped) or else the exception's text."""
    sys.stderr.flush()
    saved = os.dup(2)
    with tempfile.TemporaryFile() as sink:
        os.dup2(sink.fileno(), 2)
        try:
            result = call()
            error = None
        except (ValueError, RuntimeError) as exc:
            error = exc
        finally:
            os.dup2(saved, 2)
            os.close(saved)
        sink.seek(0)
        lines = [line.strip() for line in sink.read().decode("utf-8", "replace").splitlines()]
    messages = [line for line in lines if line and not line.startswith("at line ")]
    if error is not None:
        reason = "; ".join(m.removeprefix("Error:").strip() for m in messages) or str(error)
        raise ModelError(f"{what}: {reason}") from error
    for message in messages:
        warnings.warn(f"{what}: {message}", NativeWarning, stacklevel=3)
    return result
