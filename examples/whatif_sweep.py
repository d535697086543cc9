"""What-if in Python: sweep a joint of the paper's §9.1 precision hand and plot the grasp stiffness.

    python examples/whatif_sweep.py                  # prints the table
    python examples/whatif_sweep.py --out sweep.png  # and draws it

Notebook style: each block below is a cell. A grasp never changes; ``with_*`` returns a new one,
equal to loading the config with that change (the loaded hand model is re-used).
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

import graspkit

# %% The grasp of §9.1 with the synergy (74). Its preload is given as forces, which balance the
# object's weight only in this posture. Instead: a 1 N squeeze along the contact normals (c1 pushes
# along +x, c2 along -x) projected on the internal forces, plus the forces holding the 2 N weight;
# that is the paper's preload f = [1, 1, -1, 1] here, and it is re-balanced in every posture.
g = graspkit.load("paper_precision_synergy")
g = g.with_preload(squeeze=1.0).with_contacts({"c1": {"normal": [1.0, 0.0, 0.0]}, "c2": {"normal": [-1.0, 0.0, 0.0]}})
print(g)
C0 = g.analyze().compliance
print(f"C_g(u.x, w.x) = {C0['u.x', 'w.x']:.4f} m/N (paper §9.1: 0.5129)")

# %% Sweep the first joint of finger 1 (j1): contact c1 (given in its link frame) moves and turns
# with the fingertip; the object stays where the config puts it.
angles = np.linspace(-0.2, 0.2, 9)
rows = []
for a in angles:
    ga = g.with_joints({"j1": float(a)})      # a new grasp; g is unchanged
    res = ga.analyze()
    K = res.stiffness                         # labelled: rows w.x w.y w.rz, columns u.x u.y u.rz
    C = res.compliance
    rows.append((a, K["w.x", "u.x"], K["w.y", "u.y"], K["w.rz", "u.rz"], C["u.x", "w.x"],
                 res.internal_forces.shape[1]))
assert g.config.joints["j1"] == 0.0           # the sweep did not touch g

# %% A table (a pandas DataFrame when pandas is installed: pip install 'graspkit[pandas]')
head = ("j1 [rad]", "K_xx [N/m]", "K_yy [N/m]", "K_rz [N·m/rad]", "C_xx [m/N]", "internal forces")
print("  ".join(f"{h:>15s}" for h in head))
for r in rows:
    print("  ".join(f"{x:15.4f}" if isinstance(x, float) else f"{x:15d}" for x in (float(r[0]), *map(float, r[1:5]), r[5])))
k0 = rows[len(rows) // 2]
print(f"at j1 = 0: K_xx = {k0[1]:.4f} N/m, C_xx = {k0[4]:.4f} m/N")


def plot(out: str) -> None:
    """Stiffness entries against j1 (matplotlib, Agg)."""
    from matplotlib.figure import Figure

    A = np.array([r[:4] for r in rows], dtype=float)
    fig = Figure(figsize=(6.0, 3.6), dpi=110, layout="constrained")
    ax = fig.add_subplot(1, 1, 1)
    for k, (lab, style) in enumerate((("K_xx [N/m]", "o-"), ("K_yy [N/m]", "s-"), ("K_rz [N·m/rad]", "^-")), 1):
        ax.plot(A[:, 0], A[:, k], style, label=lab)
    ax.set_xlabel("j1 [rad] (finger 1, first joint)")
    ax.set_ylabel("grasp stiffness diagonal")
    ax.set_title("§9.1 precision grasp with synergy (74): stiffness vs. j1", fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.savefig(out)
    print(f"wrote {out}")


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description="sweep j1 of the precision hand, print (and plot) the grasp stiffness")
    ap.add_argument("--out", help="write the plot to this PNG file")
    args = ap.parse_args()
    if args.out:
        plot(args.out)
    sys.exit(0)
