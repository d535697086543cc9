# Made by `graspkit close configs/open/paper_precision_close.yaml --mode freeze` (graspkit 0.1.0):
# the hand closed from that config's joints (t = 0.15, sigma = [0.15]); contacts found on both
# surfaces, in link frames (gaps: c1 2.22e-13 mm, c2 0 mm). Stopped joints: j1 (contact c1), j2
# (contact c1), j3 (contact c2), j4 (contact c2).
name: Paper §9.1 precision hand closed onto its circle along the synergy S (74)
hand: paper_precision
plane: xy
joints: {j1: 1.0408340855860843e-16, j2: -1.3010426069826053e-18, j3: -1.0408340855860843e-16, j4: 1.3010426069826053e-18}
contacts:
- name: c1
  link: f1_tip
  frame: link
  point: [2.220446049250313e-16, -2.2822269840988745e-32, 0.0]
  normal: [1.0, 4.384353123609852e-13, 0.0]
- name: c2
  link: f2_tip
  frame: link
  point: [0.0, 0.0, 0.0]
  normal: [-1.0, 4.384353123609852e-13, 0.0]
contact_stiffness: 10.0
object:
  pose:
    position: [1.5, 1.8660254037844386, 0.0]
  shape: {type: circle, radius: 1.0}
preload:
  forces:
    c1: [-1.0, 1.0]
    c2: [1.0, 1.0]
  external_wrench: [0.0, -2.0, 0.0]
joint_stiffness: 10.0
actuation: soft_synergy
synergies:
  names: [squeeze]
  matrix: {j1: -0.2866, j2: 0.0034, j3: 0.2866, j4: -0.0034}
  stiffness: 10.0
