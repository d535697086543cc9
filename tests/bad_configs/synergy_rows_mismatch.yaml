hand: ../../graspkit/models/paper_precision/hand.urdf
plane: xy
contacts:
  - {name: c1, link: f1_tip, point: [0, 0, 0], model: planar_hard_finger}
  - {name: c2, link: f2_tip, point: [0, 0, 0], model: planar_hard_finger}
contact_stiffness: 10.0
object:
  pose: {position: [1.5, 1.8660254037844386, 0.0]}
preload:
  forces: {c1: [1.0, 1.0], c2: [-1.0, 1.0]}
  external_wrench: [0.0, -2.0, 0.0]
joint_stiffness: 10.0
actuation: soft_synergy
synergies:
  matrix: {j1: [0.1, 0.2], j2: [0.3], j3: [0.1, 0.0], j4: [0.0, 0.1]}
