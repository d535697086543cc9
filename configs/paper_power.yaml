# Paper §9.2: power grasp of a square (side 2L) by the planar "spider" hand (elastic joints, eq. 125).
name: "Paper §9.2 power grasp (elastic joints)"
hand: paper_power
plane: xy
joints: {j1: 0.0, j2: 0.0, j3: 0.0, j4: 0.0, j5: 0.0, j6: 0.0, j7: 0.0, j8: 0.0}   # reference = URDF geometry
contacts:                    # planar hard fingers at the square's corners, frames parallel to the palm; normal: for friction
  - {name: c1, link: c1, point: [0, 0, 0], model: planar_hard_finger,
     normal: [1, 0, 0], rotation: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}   # (0.5, 1.5), after joints 1-3
  - {name: c2, link: c2, point: [0, 0, 0], model: planar_hard_finger,
     normal: [1, 0, 0], rotation: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}   # (0.5, 3.5), after joints 1-4
  - {name: c3, link: c3, point: [0, 0, 0], model: planar_hard_finger,
     normal: [-1, 0, 0], rotation: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}   # (2.5, 1.5), after joints 5-7
  - {name: c4, link: c4, point: [0, 0, 0], model: planar_hard_finger,
     normal: [-1, 0, 0], rotation: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}   # (2.5, 3.5), after joints 5-8
contact_stiffness: 10.0      # k_c [N/m]
object:
  pose: {position: [1.5, 2.5, 0.0]}          # centre of the square
  shape: {type: square, size: [2.0, 2.0]}
preload:                     # f̄ = [1, 1, 1, -1, -1, 1, -1, -1] N: unit components pointing inwards
  forces: {c1: [1.0, 1.0], c2: [1.0, -1.0], c3: [-1.0, 1.0], c4: [-1.0, -1.0]}
  external_wrench: [0.0, 0.0, 0.0]           # zero resultant: w̄ = 0
joint_stiffness: 10.0        # k_q [N·m/rad]
actuation: elastic
