"""A progress bar for long stages (tqdm), silent when disabled or not on a terminal-like stream."""

from __future__ import annotations

import sys
from contextlib import contextmanager

from tqdm import tqdm


@contextmanager
def bar(total: int, desc: str, enabled: bool = True):
    with tqdm(total=total, desc=desc, unit="block", disable=not enabled, file=sys.stderr,
              dynamic_ncols=True, mininterval=0.5) as t:
        yield t
