"""Write synthetic stand-ins for the Appendix measurements, generated from Table 1.

Two CSV files in the formats of ``data/measurements/README.md``, which
:mod:`fistage.identification` reads and fits:

* ``steady_state_friction.csv`` — ``velocity_m_s,force_N``: steady sliding
  friction f_ss(v) (Eq. 37) with Gaussian force noise;
* ``frf.csv`` — ``frequency_Hz,magnitude_m_per_N``: the pre-motion FRF
  magnitude |G(j·2πf)| (Eq. 40) with log-normal noise.

Each file opens with ``#`` lines stating that it is synthetic, the generating
values, the noise and the seed. The same seed writes the same files.

    python -m pipeline.synthesize [--out data/measurements] [--seed 2024]
"""

from __future__ import annotations

import argparse
from pathlib import Path

from fistage.identification import (
    SYNTHETIC_FORCE_NOISE,
    SYNTHETIC_FREQUENCY_RANGE,
    SYNTHETIC_MAGNITUDE_NOISE,
    SYNTHETIC_POINTS,
    SYNTHETIC_VELOCITY_RANGE,
    synthetic_measurements,
    write_csv,
)
from fistage.params import Params

DEFAULT_OUT = Path(__file__).resolve().parent.parent / "data" / "measurements"
DEFAULT_SEED = 2024
STEADY_STATE_FILE = "steady_state_friction.csv"
FRF_FILE = "frf.csv"


def _provenance(seed: int) -> list[str]:
    return [
        "SYNTHETIC DATA, not measured: generated from Table 1 of the paper (fistage.params.Params defaults)",
        f"with seed {seed} by `python -m pipeline.synthesize --seed {seed}` (pipeline/synthesize.py).",
    ]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m pipeline.synthesize", description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT,
                        help="directory to write the two CSV files to (default: the repository's data/measurements)")
    parser.add_argument("--seed", type=int, default=DEFAULT_SEED,
                        help=f"seed of the noise generator, ≥ 0 (default: {DEFAULT_SEED})")
    args = parser.parse_args(argv)
    if args.seed < 0:
        parser.error(f"--seed must be >= 0 (got {args.seed})")

    p = Params()
    steady, frf = synthetic_measurements(seed=args.seed, params=p)
    args.out.mkdir(parents=True, exist_ok=True)

    lo, hi = SYNTHETIC_VELOCITY_RANGE
    steady_path = args.out / STEADY_STATE_FILE
    write_csv(steady_path, steady, _provenance(args.seed) + [
        "Stage 1 (Eq. 37): steady sliding friction force f_ss at constant velocity v.",
        f"Model: fS={p.fS!r} N, fC={p.fC!r} N, vs={p.vs!r} m/s, sigma2={p.sigma2!r} N*s/m;",
        f"{SYNTHETIC_POINTS} velocities log-spaced over {lo!r}..{hi!r} m/s; "
        f"additive force noise N(0, ({SYNTHETIC_FORCE_NOISE!r} N)^2).",
    ])

    lo, hi = SYNTHETIC_FREQUENCY_RANGE
    frf_path = args.out / FRF_FILE
    write_csv(frf_path, frf, _provenance(args.seed) + [
        "Stage 2 (Eq. 40): FRF magnitude |G(j 2 pi f)| from servo force to table displacement.",
        f"Model: m_alpha={p.m_alpha!r} kg, sigma0={p.sigma0!r} N/m, sigma1={p.sigma1!r} N*s/m, "
        f"sigma2={p.sigma2!r} N*s/m;",
        f"{SYNTHETIC_POINTS} frequencies log-spaced over {lo!r}..{hi!r} Hz; "
        f"multiplicative noise exp(N(0, {SYNTHETIC_MAGNITUDE_NOISE!r}^2)).",
    ])

    for path in (steady_path, frf_path):
        print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
