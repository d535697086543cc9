"""Median wall time of graspkit.kinematics.grasp.linearize() on the Allegro right hand with 4 soft-finger
fingertip contacts (plain script: ``python benchmarks/linearize.py [repeats]``)."""

import statistics
import sys
import time

import numpy as np

from graspkit.kinematics.contacts import Contact
from graspkit.kinematics.grasp import Grasp, linearize
from graspkit.kinematics.hand import Hand


def main(repeats: int = 200) -> None:
    hand = Hand.load("allegro_right_hand")
    rng = np.random.default_rng(0)
    hand.set_configuration(dict(zip(hand.joint_names, rng.uniform(hand.lower, hand.upper))))
    tips = ["link_3.0_tip", "link_15.0_tip", "link_7.0_tip", "link_11.0_tip"]
    contacts = [Contact(f"c{i + 1}", t, (0.0, 0.0, 0.0), normal=(0.0, 0.0, 1.0), model="soft_finger", stiffness=100.0)
                for i, t in enumerate(tips)]
    grasp = Grasp(hand, contacts, preload=rng.normal(size=16), Kq=1.0)
    linearize(grasp)                        # warm-up (includes the one-time Hessian layout check)
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        linearize(grasp)
        times.append(time.perf_counter() - t0)
    med = statistics.median(times)
    print(f"linearize(allegro_right_hand, 4 soft-finger contacts, nq=16, c=16): "
          f"median {med * 1e3:.3f} ms over {repeats} runs (min {min(times) * 1e3:.3f} ms)")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 200)
