"""Random grasps on the Allegro right hand for the linearize tests (one builder, shared).

``random_scene`` draws, from ``rng`` and in this order: the hand's configuration (uniform in its
limits), then per contact its orientation (a rotation for odd indices, else a normal) and its
point on the fingertip link (frame ``world`` for contact 1, else ``link``), then the object
frame's rotation (if ``rotate_object``) and position (for even ``n``)."""

import numpy as np
import pinocchio as pin
import pytest

from graspkit.kinematics.contacts import Contact
from graspkit.kinematics.grasp import ObjectFrame
from graspkit.kinematics.hand import Hand

#: fingertip links of the Allegro right hand (thumb, index, middle, ring)
TIPS = ["link_3.0_tip", "link_15.0_tip", "link_7.0_tip", "link_11.0_tip"]
STIFFNESS = {"normal": 100.0, "tangential": 50.0, "torsional": 0.1, "rolling": 0.2}


@pytest.fixture(scope="module")
def allegro():
    """The Allegro right hand (a test module that imports this fixture gets one per module)."""
    return Hand.load("allegro_right_hand")


def scene_grid(test):
    """Parametrise ``test`` over the grid of :func:`random_scene`: every contact model, both
    parametrisations of u, 1, 2 and 4 contacts."""
    for name, values in (("model", ["frictionless", "hard_finger", "soft_finger", "complete"]),
                         ("u_param", ["world", "body"]), ("n", [1, 2, 4])):
        test = pytest.mark.parametrize(name, values)(test)
    return test


def unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


def random_scene(hand, rng: np.random.Generator, model: str, u_param: str, n: int, *,
                 rotate_object: bool = True) -> tuple[list, ObjectFrame]:
    """``(contacts, object frame)`` of ``n`` random contacts of ``model`` on the fingertips, the
    hand set to a random configuration."""
    hand.set_configuration(dict(zip(hand.joint_names, rng.uniform(hand.lower, hand.upper))))
    cts = []
    for i in range(n):
        kw = {"rotation": pin.exp3(rng.normal(size=3))} if i % 2 else {"normal": unit(rng.normal(size=3))}
        cts.append(Contact(f"c{i}", TIPS[i], rng.normal(scale=0.01, size=3), model=model,
                           frame="world" if i == 1 else "link", stiffness=STIFFNESS, **kw))
    obj = ObjectFrame(rotation=pin.exp3(rng.normal(size=3)) if rotate_object else None, u_param=u_param,
                      position=None if n % 2 else rng.normal(scale=0.05, size=3))
    return cts, obj
