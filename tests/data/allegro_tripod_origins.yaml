# The Allegro tripod as bundled before issue #17 (contacts at the fingertip link origins, so the sphere
# sinks into the fingertips): issue #15 measured the stiffness eigenvalue -0.66 on it with a 10 N squeeze.
# Allegro right hand (example-robot-data) holding a sphere (radius 4 cm) with the thumb, index and
# middle fingertips: hard-finger contacts, a squeezing preload and two soft synergies.
# Joint values put the three fingertip origins on the sphere (radius 0.0399 m, centre in the plane
# of the tips); contact points are those origins (world frame, 0.01 mm rounding), normals point
# from each tip to the sphere centre. Regenerate with examples/allegro_tripod.py --design.
name: "Allegro right hand, tripod grasp of a sphere (soft synergies)"
hand: allegro_right_hand
joints:                      # [rad]; q order is index (0-3), thumb (12-15), middle (4-7), ring (8-11)
  joint_0.0: 0.0
  joint_1.0: 0.8
  joint_2.0: 0.8
  joint_3.0: 0.4
  joint_4.0: 0.0
  joint_5.0: 0.8
  joint_6.0: 0.8
  joint_7.0: 0.4
  joint_12.0: 1.19           # thumb rotation: its lower limit is 0.263 (> 0)
  joint_13.0: 0.75
  joint_14.0: 0.5
  joint_15.0: 0.5
contacts:
  - name: thumb
    link: link_15.0_tip
    frame: world
    point: [0.11549, 0.02471, -0.02932]
    normal: [-0.1946, -0.0689, 0.9785]
    model: hard_finger
  - name: index
    link: link_3.0_tip
    frame: world
    point: [0.10140, 0.04714, 0.04009]
    normal: [0.1583, -0.6306, -0.7598]
    model: hard_finger
  - name: middle
    link: link_7.0_tip
    frame: world
    point: [0.10140, 0.00000, 0.04249]
    normal: [0.1583, 0.5500, -0.8200]
    model: hard_finger
contact_stiffness: {normal: 2000.0, tangential: 1000.0}    # [N/m]
object:
  pose: {position: [0.10772, 0.02196, 0.00975]}            # sphere centre [m]; axes parallel to the palm
  shape: {type: sphere, radius: 0.0399}
preload:
  squeeze: 2.0               # [N] along each normal, projected onto the internal forces
  external_wrench: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]          # w̄ [N, N·m]: no load (weight compensated)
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
