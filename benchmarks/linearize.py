"""Median wall time of graspkit.kinematics.grasp.linearize() on the Allegro right hand with 4 soft-finger
fingertip contacts (plain script: ``python benchmarks/linearize.py [repeats]``).

Printed beside it, in the same run: Pinocchio's own kinematics pass for the model (joint Jacobians,
frame placements, kinematic Hessians: the floor of ``linearize``) and the ratio to the issue #14
target of 100 us. The finite-difference check of Pinocchio's Hessian memory layout
(``kinematics.hand.check_hessian_layout``) runs once per process, in the warm-up call (and the
check that the Hessians vanish outside each joint's support once per model and joints). The
repeated calls reuse the grasp's plan (``grasp._Plan``: what does not depend on the configuration
or the preload); the last line times a new Grasp each call: its per-grasp plan built in the call,
the plan's structure shared with earlier grasps of the same hand model and contacts (the memo
``kinematics.grasp._PLANS``), and with that memo emptied before each call (the first grasp of a
hand + contact layout in a process).
"""

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")   # before numpy is imported (small matrices)
if "OPENBLAS_CORETYPE" in os.environ:                # old-OpenBLAS workaround that slows a current
    os.environ.pop("OPENBLAS_CORETYPE")              # numpy: unset in this process only
    os.environ.pop("OPENBLAS_L2_SIZE", None)

import statistics  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402
import pinocchio as pin  # noqa: E402

from graspkit.kinematics.contacts import Contact  # noqa: E402
from graspkit.kinematics import grasp as grasp_module  # noqa: E402
from graspkit.kinematics.grasp import Grasp, linearize  # noqa: E402
from graspkit.kinematics.hand import Hand, check_hessian_layout  # noqa: E402

TARGET = 100e-6                                      # seconds (issue #14)


def main(repeats: int = 200) -> None:
    hand = Hand.load("allegro_right_hand")
    rng = np.random.default_rng(0)
    hand.set_configuration(dict(zip(hand.joint_names, rng.uniform(hand.lower, hand.upper))))
    tips = ["link_3.0_tip", "link_15.0_tip", "link_7.0_tip", "link_11.0_tip"]
    contacts = [Contact(f"c{i + 1}", t, (0.0, 0.0, 0.0), normal=(0.0, 0.0, 1.0), model="soft_finger", stiffness=100.0)
                for i, t in enumerate(tips)]
    grasp = Grasp(hand, contacts, preload=rng.normal(size=16), Kq=1.0)
    t0 = time.perf_counter()
    linearize(grasp)                        # warm-up (includes the one-time Hessian layout check)
    warm = time.perf_counter() - t0
    m, d, q = hand.model, hand.data, hand.q
    times, floor = [], []
    for _ in range(repeats):                # alternate, so that the machine's load hits both alike
        t0 = time.perf_counter()
        linearize(grasp)
        times.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        pin.computeJointJacobians(m, d, q)
        pin.updateFramePlacements(m, d)
        pin.computeJointKinematicHessians(m, d, q)
        floor.append(time.perf_counter() - t0)
    fresh, first = [], []                   # a new Grasp each call: its linearize plan is built too
    for _ in range(max(repeats // 4, 25)):  # (alternately with the plans' memo emptied)
        for acc, clear in ((fresh, False), (first, True)):
            g = Grasp(hand, contacts, preload=grasp.preload, Kq=1.0)
            if clear:
                grasp_module._PLANS.clear()
            t0 = time.perf_counter()
            linearize(g)
            acc.append(time.perf_counter() - t0)
    med, pmed = statistics.median(times), statistics.median(floor)
    print(f"Hessian layout: {check_hessian_layout()} (finite-difference check in the warm-up call, {warm * 1e3:.1f} ms)")
    print(f"Pinocchio kinematics pass (Jacobians + placements + Hessians): median {pmed * 1e6:.1f} us")
    print(f"linearize(allegro_right_hand, 4 soft-finger contacts, nq=16, c=16): "
          f"median {med * 1e3:.3f} ms over {repeats} runs (min {min(times) * 1e3:.3f} ms); "
          f"target {TARGET * 1e3:.3f} ms -> ratio {TARGET / med:.2f} (>= 1 meets it)")
    print(f"  of which not Pinocchio's pass: {(med - pmed) * 1e6:.1f} us; a new Grasp each call (its plan - contact "
          f"layout, frames, K_c, K_q - built in the call, its structure shared): median {statistics.median(fresh) * 1e3:.3f} ms; "
          f"the first grasp of this hand + contact layout (the plans' memo emptied): median {statistics.median(first) * 1e3:.3f} ms")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 200)
