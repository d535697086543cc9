# The paradigmatic human hand (SynGrasp's), thumb, index and middle fingertips on a small sphere.
# Its URDF has no collision geometry: the fingertip pulps are 8 mm spheres (link_geometry), 8 mm
# behind each tip frame. Open posture: the Santello mean posture + 0.2 along the first synergy;
# `graspkit close` drives minus the first synergy (closing.rates) until the three pulps touch.
name: Human hand tripod (thumb, index, middle) on a small sphere, 2 Santello synergies
hand: human_paradigmatic
joints:   # Santello mean posture + 0.2 PC1 [rad]
  thumb_1: -0.998371
  thumb_2: 1.810120
  thumb_3: -0.395761
  thumb_4: 0.081103
  index_1: 0.482094
  index_2: 0.417960
  index_3: 1.013356
  index_4: 0.675570
  middle_1: 0.000000
  middle_2: 0.427001
  middle_3: 1.020860
  middle_4: 0.680573
  ring_1: -0.263013
  ring_2: 0.514218
  ring_3: 1.207447
  ring_4: 0.804965
  little_1: -0.599317
  little_2: 0.768956
  little_3: 1.066724
  little_4: 0.711149
link_geometry:
  thumb_tip: {type: sphere, radius: 0.008, position: [-0.008, 0.0, 0.0]}
  index_tip: {type: sphere, radius: 0.008, position: [-0.008, 0.0, 0.0]}
  middle_tip: {type: sphere, radius: 0.008, position: [-0.008, 0.0, 0.0]}
contacts:
  - {name: thumb, link: thumb_tip, model: soft_finger}
  - {name: index, link: index_tip, model: soft_finger}
  - {name: middle, link: middle_tip, model: soft_finger}
contact_stiffness: {normal: 2000.0, tangential: 1000.0, torsional: 0.05}   # fingertip pulp [N/m, N*m/rad]
object:
  pose: {position: [-0.0181, 0.0712, -0.0518]}   # sphere tangent to the three pulps near the mean posture
  shape: {type: sphere, radius: 0.0246}
preload: {squeeze: 2.0}      # N along each normal, projected on the internal forces
friction: 0.5                # mu of the fingertip pads (graspkit forces, quality); --mu overrides
torsional_friction: 0.005    # soft fingers: |m_n| <= 0.005 m * f_n
joint_stiffness: 0.5         # N*m/rad
actuation: soft_synergy
synergies: {set: santello, count: 2, stiffness: 1.0}
closing: {rates: [-1.0, 0.0]}
