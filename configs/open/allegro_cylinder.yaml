# Allegro right hand wrapping a cylinder (radius 35 mm, axis along the palm's y) with all four
# fingertips: thumb below, index/middle/ring above. `graspkit close` drives the close_all synergy.
name: "Allegro right hand, four-finger grasp of a cylinder (closed from geometry)"
hand: allegro_right_hand
joints: {joint_12.0: 1.19, joint_13.0: 0.3}    # open: fingers straight, thumb opposed
contacts:
  - {name: thumb, link: link_15.0_tip}
  - {name: index, link: link_3.0_tip}
  - {name: middle, link: link_7.0_tip}
  - {name: ring, link: link_11.0_tip}
contact_stiffness: {normal: 2000.0, tangential: 1000.0}    # [N/m]
object:
  pose: {position: [0.09, 0.0, 0.01], rpy: [1.5707963267948966, 0.0, 0.0]}   # cylinder axis = palm y
  shape: {type: cylinder, radius: 0.035, length: 0.2}
preload: {squeeze: 2.0}      # [N]
joint_stiffness: 2.0         # k_q [N·m/rad]
actuation: soft_synergy
synergies:
  names: [close_all]
  matrix:
    joint_1.0: 0.4
    joint_2.0: 0.4
    joint_3.0: 0.3
    joint_5.0: 0.4
    joint_6.0: 0.4
    joint_7.0: 0.3
    joint_9.0: 0.4
    joint_10.0: 0.4
    joint_11.0: 0.3
    joint_13.0: 0.2
    joint_14.0: 0.3
    joint_15.0: 0.3
  stiffness: 5.0
