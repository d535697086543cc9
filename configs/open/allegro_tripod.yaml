# Allegro right hand (example-robot-data), open: thumb opposed, fingers 0.3 rad open along close_all.
# `graspkit close` drives synergy 1 (close_all) until the 12 mm fingertip spheres of thumb, index
# and middle touch the 4 cm sphere (freeze: each finger stops where it touches).
name: "Allegro right hand, tripod grasp of a sphere (soft synergies, closed from geometry)"
hand: allegro_right_hand
joints:                      # [rad] open posture
  joint_1.0: 0.5
  joint_2.0: 0.5
  joint_3.0: 0.2
  joint_5.0: 0.5
  joint_6.0: 0.5
  joint_7.0: 0.2
  joint_12.0: 1.19           # thumb rotation: its lower limit is 0.263 (> 0)
  joint_13.0: 0.6
  joint_14.0: 0.3
  joint_15.0: 0.3
contacts:
  - {name: thumb, link: link_15.0_tip, model: hard_finger}
  - {name: index, link: link_3.0_tip, model: hard_finger}
  - {name: middle, link: link_7.0_tip, model: hard_finger}
contact_stiffness: {normal: 2000.0, tangential: 1000.0}    # [N/m]
object:
  pose: {position: [0.10772, 0.02196, 0.00975]}            # sphere centre [m]; axes parallel to the palm
  shape: {type: sphere, radius: 0.0399}
preload:
  squeeze: 2.0               # [N] along each normal, projected onto the internal forces
  external_wrench: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
friction: 0.5                # mu of the fingertips (graspkit forces, quality); --mu overrides
joint_stiffness: 2.0         # k_q [N·m/rad]
actuation: soft_synergy
synergies:
  names: [close_all, thumb_opposition]
  matrix:                    # joint -> [close_all, thumb_opposition]; unlisted joints: 0
    joint_1.0:  [0.40, 0.00]
    joint_2.0:  [0.40, 0.00]
    joint_3.0:  [0.30, 0.00]
    joint_5.0:  [0.40, 0.00]
    joint_6.0:  [0.40, 0.00]
    joint_7.0:  [0.30, 0.00]
    joint_9.0:  [0.40, 0.00]
    joint_10.0: [0.40, 0.00]
    joint_11.0: [0.30, 0.00]
    joint_12.0: [0.00, 0.60]
    joint_13.0: [0.20, 0.50]
    joint_14.0: [0.30, 0.20]
    joint_15.0: [0.30, 0.20]
  stiffness: 5.0             # K_sigma
closing: {synergy: 1}        # close along close_all
