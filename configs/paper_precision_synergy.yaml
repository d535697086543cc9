# Paper §9.1 with the soft synergy S of eq. (74) (FGM of eq. 33).
name: "Paper §9.1 precision grasp with one soft synergy (eq. 33, S of eq. 74)"
hand: paper_precision
plane: xy
joints: {j1: 0.0, j2: 0.0, j3: 0.0, j4: 0.0}     # second links at 30° toward the object (URDF geometry)
contacts:                    # planar hard fingers, frames parallel to the palm; normal: the true one, for friction
  - {name: c1, link: f1_tip, point: [0, 0, 0], model: planar_hard_finger,
     normal: [1, 0, 0], rotation: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}
  - {name: c2, link: f2_tip, point: [0, 0, 0], model: planar_hard_finger,
     normal: [-1, 0, 0], rotation: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}
contact_stiffness: 10.0      # k_c [N/m]
object:
  pose: {position: [1.5, 1.8660254037844386, 0.0]}   # circle centre (1.5, 1 + √3/2)
  shape: {type: circle, radius: 1.0}
preload:
  forces: {c1: [1.0, 1.0], c2: [-1.0, 1.0]}   # f̄ = [1, 1, -1, 1] N
  external_wrench: [0.0, -2.0, 0.0]           # w̄ balancing it: G f̄ + w̄ = 0 (the object's weight)
joint_stiffness: 10.0        # k_q [N·m/rad]
actuation: soft_synergy
synergies:
  names: [squeeze]
  matrix: {j1: -0.2866, j2: 0.0034, j3: 0.2866, j4: -0.0034}   # S (74)
  stiffness: 10.0           # k_sigma
