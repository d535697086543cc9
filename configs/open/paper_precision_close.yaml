# Open posture of the paper's precision hand (sec. 9.1): sigma = -0.15 along the synergy S of eq. (74).
# `graspkit close` moves it along S until both point tips touch the circle: the grasp of sec. 9.1
# (q = 0), with contact frames whose y axis is the circle's inward normal.
name: "Paper §9.1 precision hand closed onto its circle along the synergy S (74)"
hand: paper_precision        # point tips (zero-radius collision spheres) on f1_tip and f2_tip
plane: xy
joints: {j1: 0.04299, j2: -0.00051, j3: -0.04299, j4: 0.00051}    # -0.15 S
contacts:                    # found on the surfaces: no point, no normal
  - {name: c1, link: f1_tip}
  - {name: c2, link: f2_tip}
contact_stiffness: 10.0      # k_c [N/m]
object:
  pose: {position: [1.5, 1.8660254037844386, 0.0]}   # circle centre (1.5, 1 + √3/2)
  shape: {type: circle, radius: 1.0}
preload:                     # f̄ = [1, 1, -1, 1] N of the paper in world axes, here in the found frames
  forces: {c1: [-1.0, 1.0], c2: [1.0, 1.0]}           # (y = inward normal, x = y × z)
  external_wrench: [0.0, -2.0, 0.0]
joint_stiffness: 10.0        # k_q [N·m/rad]
actuation: soft_synergy
synergies:
  names: [squeeze]
  matrix: {j1: -0.2866, j2: 0.0034, j3: 0.2866, j4: -0.0034}   # S (74)
  stiffness: 10.0
