"""Bad input: one exception base for everything a user can get wrong, and the one way commands report it.

A corpus file, a config value, a run folder or a request that cannot be used raises an ``InputError`` whose
message names the file, row or field; the commands print it as one line and exit with status 2.
"""

from __future__ import annotations

import sys
from collections.abc import Iterator
from contextlib import contextmanager

__all__ = ["InputError", "ConfigError", "one_line_errors", "first_line"]


class InputError(ValueError):
    """Input that cannot be used; the message says which file, row, field or value, and what to do."""


class ConfigError(InputError):
    """A config value out of its range or of the wrong type, found before anything is loaded."""


def first_line(e: BaseException, limit: int = 200) -> str:
    """The first line of an exception's message (its type when it has none), for quoting inside one line."""
    text = str(e).strip()
    return text.splitlines()[0][:limit] if text else type(e).__name__


@contextmanager
def one_line_errors() -> Iterator[None]:
    """Turn an ``InputError`` into one line on standard error and exit status 2."""
    try:
        yield
    except InputError as e:
        print("error: " + " ".join(str(e).split()), file=sys.stderr)
        sys.exit(2)
