"""What the console scripts (``m2acd-train``, ``-eval``, ``-compare``, ``-sweep``) share: the
argparse type of their JSON-object options, and the errors that are the user's (one line on
stderr, exit code 2) rather than a bug (a traceback)."""

from __future__ import annotations

import argparse
import json

#: A bad value (``ValueError``: ranges, types, names; ``CheckpointError`` and ``PolicyError``
#: are ones) or a path that cannot be used (``OSError``: an ``--out`` that is a file, a missing
#: input).
USER_ERRORS = (ValueError, OSError)


def json_object(text: str) -> dict:
    """``text`` as a JSON object (``--env-kwargs '{"max_steps": 50}'``); anything else, valid
    JSON or not, is an argparse error naming what was given."""
    try:
        value = json.loads(text)
    except ValueError as e:
        raise argparse.ArgumentTypeError(f"not JSON ({e}): {text!r}") from e
    if not isinstance(value, dict):
        raise argparse.ArgumentTypeError(f"expected a JSON object {{...}}, got {text!r}")
    return value
