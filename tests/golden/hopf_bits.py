"""Hold a change of the Hopf kernels to the bit: dump every array the continuation gives over 24 planes, or
compare with such a dump byte for byte.

    .venv/bin/python tests/golden/hopf_bits.py /tmp/before.npz            # with the code before the change
    .venv/bin/python tests/golden/hopf_bits.py --check /tmp/before.npz    # with the code after it

The planes: Figs. 3's, 5's and 22's, kd–ki, gain lines both ways, small steps and a short point budget, and
planes whose axes move the friction (v_r, σ1, σ0) or the design (k, c, υk, m_b). Per plane, with l1 and without:
the curves' seven arrays and ends, the special points, the skipped seeds and ω_ref; with l1 also ``l1_at``
along the first curve and ``continue_hopf`` from its middle point. A plane without a seed gives its error
message. The dump is not kept in the repository: its bits depend on the machine's libm and CPU
(tests/test_golden.py holds the stored figures to tolerances instead). The Hopf restructurings since commit
947906b were checked with a dump of this kind.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "src"))

from fistage import hopf  # noqa: E402
from fistage.params import Params  # noqa: E402

G = (1e3, 1e7, 1.0, 1e4)
ZOOM = (1e4, 2e5, 20.0, 2e3)
PLANES = [  # system, base, x, y, box, along, at, options
    ("alpha", Params(ki=0.0), "kp", "kd", G, "kd", 2e4, None),
    ("beta", Params(ki=0.0), "kp", "kd", G, "kd", 2e4, None),
    ("beta", Params(ki=0.0, vr=0.005), "kp", "kd", G, "kd", 2e4, None),
    ("beta", Params(ki=0.0, vr=0.02), "kp", "kd", G, "kd", 2e4, None),
    ("beta", Params(ki=0.0, vr=0.005), "kp", "kd", ZOOM, "kd", 5e4, None),
    ("beta", Params(ki=0.0, vr=0.02), "kp", "kd", ZOOM, "kd", 5e4, None),
    ("alpha", Params(), "kp", "ki", (1e3, 1e7, 1e3, 1e9), "ki", 2e4, None),
    ("beta", Params(), "kp", "ki", (1e3, 1e7, 1e3, 1e9), "ki", 2e4, None),
    ("alpha", Params(), "kd", "ki", (1.0, 1e4, 1e3, 1e9), "ki", 200.0, None),
    ("beta", Params(), "kd", "ki", (1.0, 1e4, 1e3, 1e9), "ki", 200.0, None),
    ("beta", Params(ki=0.0), "kp", "kd", G, "kd", 2e4, hopf.ContinuationOptions(h0=1e-4, h_max=2e-4)),
    ("beta", Params(ki=0.0), "kp", "kd", G, "kd", 2e4, hopf.ContinuationOptions(max_points=30)),
    ("alpha", Params(ki=0.0), "kp", "kd", G, "kp", 20.0, None),
    ("beta", Params(ki=0.0), "kp", "kd", G, "kp", 200.0, None),
    ("beta", Params(ki=0.0), "vr", "kd", (1e-3, 0.1, 1.0, 1e4), "kd", 0.01, None),
    ("alpha", Params(ki=0.0), "vr", "kd", (1e-3, 0.1, 1.0, 1e4), "kd", 0.01, None),
    ("beta", Params(), "vr", "kp", (1e-3, 0.1, 1e3, 1e7), "kp", 0.01, None),
    ("beta", Params(ki=0.0), "kfi", "cfi", (1e3, 1e6, 0.1, 100.0), "kfi", 2.0, None),
    ("beta", Params(), "kfi", "cfi", (1e3, 1e6, 0.1, 100.0), "kfi", 2.0, None),
    ("beta", Params(ki=0.0), "sigma1", "kd", (1.0, 1e4, 1.0, 1e4), "kd", 237.0, None),
    ("beta", Params(ki=0.0), "uk", "kd", (0.1, 10.0, 1.0, 1e4), "kd", 1.0, None),
    ("beta", Params(), "kd", "uk", (1.0, 1e4, 0.1, 10.0), "kd", 1.0, None),
    ("alpha", Params(), "sigma0", "kp", (1e5, 1e8, 1e3, 1e7), "kp", 2.2e6, None),
    ("beta", Params(), "mb", "kd", (0.05, 5.0, 1.0, 1e4), "kd", 0.5, None),
]


def dump() -> dict[str, np.ndarray]:
    d = {}
    for i, (system, base, x, y, box, along, at, options) in enumerate(PLANES):
        pl = hopf.plane(system, base, x, y, box)
        for l1 in (True, False):
            try:
                r = hopf.continue_hopf_along(pl, along, at, 61, options=options, l1=l1)
            except ValueError as e:
                d[f"{i}_{l1}_err"] = np.array([str(e)])
                continue
            for j, c in enumerate(r.curves):
                for f in ("x", "y", "omega", "l1", "boundary", "u", "t"):
                    d[f"{i}_{l1}_{j}_{f}"] = np.asarray(getattr(c, f))
                d[f"{i}_{l1}_{j}_ends"] = np.array(c.ends)
            d[f"{i}_{l1}_sp"] = np.array([(s.x, s.y, s.omega, s.curve) for s in r.special]).reshape(-1, 4)
            d[f"{i}_{l1}_spk"] = np.array([s.kind for s in r.special] or [""])
            d[f"{i}_{l1}_skipped"] = np.array([r.skipped, r.wref])
            if l1 and r.curves:
                c = r.curves[0]
                d[f"{i}_l1at"] = np.asarray(hopf.l1_at(pl, c.x[::3], c.y[::3], c.omega[::3]))
                mid = len(c.x) // 2
                for j, c2 in enumerate(hopf.continue_hopf(pl, [(c.x[mid], c.y[mid])], options, l1=True).curves):
                    for f in ("x", "y", "omega", "l1", "boundary"):
                        d[f"{i}_cs_{j}_{f}"] = np.asarray(getattr(c2, f))
    return d


def differing(a: dict, b: dict) -> list[str]:
    """The keys whose arrays are not the same bytes and dtype (or are in one dump only)."""
    return sorted(k for k in set(a) | set(b)
                  if k not in a or k not in b or a[k].dtype != b[k].dtype or a[k].tobytes() != b[k].tobytes())


def main(argv: list[str]) -> int:
    if len(argv) == 2 and argv[0] == "--check":
        bad = differing(dict(np.load(argv[1])), dump())
        print(f"{len(bad)} arrays differ" + (f": {', '.join(bad[:10])}" if bad else ""))
        return 1 if bad else 0
    if len(argv) != 1:
        print(__doc__)
        return 2
    d = dump()
    np.savez(argv[0], **d)
    print(f"{len(d)} arrays written to {argv[0]}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
