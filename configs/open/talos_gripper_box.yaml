# The right gripper of Talos (example-robot-data talos_full_v2: its finger joints <mimic> the one
# motor joint gripper_right_joint), alone, closing on a 9 x 4 x 3 cm box: the two fingertips of the
# double finger against the single one.
name: "Talos right gripper alone on a box (closed from geometry)"
hand: {model: talos_full_v2, root_link: gripper_right_base_link}
joints: {gripper_right_joint: 0.0}        # open
contacts:
  - {name: double_1, link: gripper_right_fingertip_1_link}
  - {name: double_2, link: gripper_right_fingertip_2_link}
  - {name: single, link: gripper_right_fingertip_3_link}
contact_stiffness: {normal: 5000.0, tangential: 2000.0}
object:
  pose: {position: [0.0, 0.0, -0.125]}
  shape: {type: box, size: [0.09, 0.04, 0.03]}
preload: {squeeze: 0.0}      # [N]: none (with a squeeze the FGM of this grasp is rank deficient at the default rtol)
joint_stiffness: 5.0         # k_q [N·m/rad]
actuation: elastic
closing:
  direction: {gripper_right_joint: -1.0}
