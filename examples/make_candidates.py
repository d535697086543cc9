"""Write a file of candidate synergy matrices for ``graspkit batch`` (a ``.npy`` stack N x n_q x n_σ).

    python examples/make_candidates.py configs/allegro_tripod.yaml 200 out/candidates.npy
    graspkit batch configs/allegro_tripod.yaml --synergies out/candidates.npy --out out/results.csv

Candidate 0 is the config's own synergy matrix S (its ``synergies`` section); the others are
reproducible random variations (seed 0, or ``--seed``) of the same size, rows in the hand's joint
order, of four kinds so that a ``--require`` filter keeps some and rejects others:

* ``S + N(0, 0.1²)`` on the joints S moves (perturbations of the designed synergies);
* random matrices on those joints only (other fingers and joints stay still);
* random matrices on every joint (every finger moves, including ones that touch nothing);
* rank-deficient ones: a perturbation of S whose last column repeats its first (rank S < n_σ).

Columns are scaled to unit norm (the batch results do not depend on the column scale except for
the force and displacement norms per unit synergy input).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np


def candidates(S: np.ndarray, n: int, seed: int = 0) -> np.ndarray:
    """``n`` candidates (n x n_q x n_σ): S itself, then perturbations, sparse and dense random ones."""
    rng = np.random.default_rng(seed)
    nq, ns = S.shape
    used = np.abs(S).sum(axis=1) > 0
    out = np.empty((n, nq, ns))
    for k in range(n):
        if k == 0:
            M = S.copy()
        elif k % 4 == 1:
            M = S + 0.1 * rng.standard_normal((nq, ns)) * used[:, None]
        elif k % 4 == 2:
            M = rng.standard_normal((nq, ns)) * used[:, None]
        elif k % 4 == 3:
            M = rng.standard_normal((nq, ns))
        else:
            M = S + 0.1 * rng.standard_normal((nq, ns)) * used[:, None]
            M[:, -1] = M[:, 0]
        norms = np.linalg.norm(M, axis=0)
        out[k] = M / np.where(norms > 0, norms, 1.0)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("config", help="grasp configuration with a synergies section (YAML)")
    ap.add_argument("n", type=int, help="number of candidates (>= 1)")
    ap.add_argument("out", help="output .npy file (its folder is created; an existing file is kept)")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)

    import graspkit

    if args.n < 1:
        print(f"{args.out}: n: must be at least 1, got {args.n}", file=sys.stderr)
        return 2
    out = Path(args.out)
    if out.suffix != ".npy":
        print(f"{out}: must end in .npy", file=sys.stderr)
        return 2
    if out.exists():
        print(f"{out} exists: kept as it is (never overwritten; remove it to make new candidates)")
        return 0
    try:
        g = graspkit.load(args.config)
    except graspkit.GraspkitError as err:
        print(str(err), file=sys.stderr)
        return 2
    S = g.built.S
    if S is None:
        print(f"{args.config}: synergies: the config has no synergy matrix to vary", file=sys.stderr)
        return 2
    stack = candidates(np.asarray(S, dtype=float), args.n, args.seed)
    out.parent.mkdir(parents=True, exist_ok=True)
    np.save(out, stack)
    print(f"wrote {out}: {stack.shape[0]} candidates of {stack.shape[1]} joints x {stack.shape[2]} synergies "
          f"(candidate 0 = the config's S)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
