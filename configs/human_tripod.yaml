# A three-finger precision grasp by the paradigmatic human hand (gallery example).
# Thumb, index and middle fingertips hold a small sphere; the hand is in the Santello mean posture,
# the sphere's centre is the centroid of the three tips, each normal points from its tip to the centre,
# and a 2 N squeeze along the normals preloads the grasp. Two Santello synergies drive the hand.
name: Human hand tripod (thumb, index, middle) on a small sphere, 2 Santello synergies
hand: human_paradigmatic
joints:   # Santello mean posture [rad]
  thumb_1: -0.9825865684823639
  thumb_2: 1.7595678201068148
  thumb_3: -0.4304627215599208
  thumb_4: 0.0915916834713841
  index_1: 0.45333636760190343
  index_2: 0.46653204003106585
  index_3: 1.059788503913098
  index_4: 0.7065256692753987
  middle_1: 0.0
  middle_2: 0.4953975734698601
  middle_3: 1.0600668962198414
  middle_4: 0.7067112641465609
  ring_1: -0.22291111676501238
  ring_2: 0.5913906823295481
  ring_3: 1.2681464016582231
  ring_4: 0.8454309344388153
  little_1: -0.5282730623203653
  little_2: 0.8393884488817642
  little_3: 1.1513236485495593
  little_4: 0.7675490990330395
contacts:   # fingertip pads, world coordinates [m]
  - {name: thumb, link: thumb_tip, frame: world, model: soft_finger,
     point: [-0.036441, 0.046472, -0.048789],
     normal: [0.275062, 0.926256, -0.257664]}
  - {name: index, link: index_tip, frame: world, model: soft_finger,
     point: [-0.035019, 0.095617, -0.058444],
     normal: [0.479189, -0.877515, 0.018558]}
  - {name: middle, link: middle_tip, frame: world, model: soft_finger,
     point: [-0.008000, 0.097889, -0.067107],
     normal: [-0.678247, -0.656574, 0.329987]}
contact_stiffness: {normal: 2000.0, tangential: 1000.0, torsional: 0.05}   # fingertip pulp [N/m, N*m/rad]
object:
  pose: {position: [-0.026486, 0.079993, -0.058113]}   # sphere centre
  shape: {type: sphere, radius: 0.0271}
preload: {squeeze: 2.0}      # N along each normal, projected on the internal forces
friction: 0.5                # mu of the fingertip pads (graspkit forces, quality); --mu overrides
torsional_friction: 0.005    # soft fingers: |m_n| <= 0.005 m * f_n
joint_stiffness: 0.5         # N*m/rad
actuation: soft_synergy
synergies: {set: santello, count: 2, stiffness: 1.0}
