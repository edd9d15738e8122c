"""A progress bar for long stages (tqdm), silent when disabled or not on a terminal-like stream."""

from __future__ import annotations

import contextvars
import sys
from contextlib import contextmanager

from tqdm import tqdm

#: ``shown()`` says whether a bar started now is drawn (None: always): figures computed side by side draw only
#: the bars of the figure whose lines are shown as they come (:mod:`pipeline.figures`)
SHOWN: contextvars.ContextVar = contextvars.ContextVar("progress_shown", default=None)


@contextmanager
def bar(total: int, desc: str, enabled: bool = True):
    shown = SHOWN.get()
    enabled = enabled and (shown is None or shown())
    with tqdm(total=total, desc=desc, unit="block", disable=not enabled, file=sys.stderr,
              dynamic_ncols=True, mininterval=0.5) as t:
        yield t
