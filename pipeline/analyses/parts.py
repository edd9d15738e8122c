"""A whole analysis as independent parts and a join, so that its parts run side by side on the cluster.

An analysis computed whole (no grid) whose work falls into pieces that do not depend on one another (the
fronts of Fig. 28) declares its ``whole`` as a :class:`Parts`: the parts' keys, the function that computes
one part, and the join that makes the analysis's result from all of them. Called like any ``whole``, it
computes the parts one after the other here and joins them (the serial path); the compute stage
(:func:`pipeline.run.compute`) instead runs every part as its own task on the cluster and joins their results
in the client. Both give the same result, bit for bit: a part depends on its key, the parameters and the
options alone, never on another part or on the order in which the parts run.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Optional


@dataclass(frozen=True)
class Parts:
    """``keys(options)``: the parts (plain, picklable values), in the order the join takes them;
    ``part(params, options, key)``: one part's result (a task of its own, on a worker);
    ``join(params, options, results)``: the analysis's result from the parts' results, in key order;
    ``cost(options, key)``: a rough relative cost of a part, so that the dearest start first."""

    keys: Callable[[Any], list]
    part: Callable[[Any, Any, Any], Any]
    join: Callable[[Any, Any, list], Any]
    cost: Optional[Callable[[Any, Any], float]] = None

    def __call__(self, params, options):
        """The serial path: every part here, one after the other, then the join."""
        return self.join(params, options, [self.part(params, options, k) for k in self.keys(options)])
