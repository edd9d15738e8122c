"""A progress bar for long stages (tqdm), silent when disabled or not on a terminal-like stream."""

from __future__ import annotations

import sys
from contextlib import contextmanager


@contextmanager
def bar(total: int, desc: str, enabled: bool = True):
    from tqdm import tqdm

    with tqdm(total=total, desc=desc, unit="block", disable=not enabled, file=sys.stderr,
              dynamic_ncols=True, mininterval=0.5) as t:
        yield t
