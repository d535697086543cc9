# The right Dex3 hand of the Unitree G1 (example-robot-data g1_29dof_with_hand_rev_1_0), taken out
# of the whole robot: its 7 joints only (legs, waist, arms and the left hand locked at 0).
# Fully actuated: `graspkit close` moves the fingers along closing.direction onto a 3 cm sphere.
name: "Unitree G1 right Dex3 hand alone, tripod grasp of a sphere (closed from geometry)"
hand: {model: g1_29dof_with_hand_rev_1_0, root_link: right_hand_palm_link}   # world = the palm frame
joints: {}                   # open: every hand joint at 0
contacts:
  - {name: thumb, link: right_hand_thumb_2_link}
  - {name: index, link: right_hand_index_1_link}
  - {name: middle, link: right_hand_middle_1_link}
contact_stiffness: {normal: 2000.0, tangential: 1000.0}    # [N/m]
object:
  pose: {position: [0.112, 0.072, 0.0]}
  shape: {type: sphere, radius: 0.03}
preload: {squeeze: 1.0}      # [N]
joint_stiffness: 1.0         # k_q [N·m/rad]
actuation: elastic
closing:
  direction: {right_hand_index_0_joint: 1.0, right_hand_index_1_joint: 1.0, right_hand_middle_0_joint: 1.0,
              right_hand_middle_1_joint: 1.0, right_hand_thumb_1_joint: -0.5, right_hand_thumb_2_joint: -1.0}
