# Made by `graspkit close configs/open/allegro_cylinder.yaml --mode freeze` (graspkit 0.1.0): the
# hand closed from that config's joints (t = 1.73994, sigma = [1.73994]); contacts found on both
# surfaces, in link frames (gaps: thumb 2.78e-14 mm, index 4.16e-14 mm, middle 0 mm, ring 2.78e-14
# mm). Stopped joints: joint_13.0 (contact thumb), joint_14.0 (contact thumb), joint_15.0 (contact
# thumb), joint_1.0 (contact index), joint_2.0 (contact index), joint_3.0 (contact index), joint_9.0
# (contact ring), joint_10.0 (contact ring), joint_11.0 (contact ring), joint_5.0 (contact middle),
# joint_6.0 (contact middle), joint_7.0 (contact middle).
name: Allegro right hand, four-finger grasp of a cylinder (closed from geometry)
hand: allegro_right_hand
joints: {joint_0.0: 0.0, joint_1.0: 0.6818246770584904, joint_2.0: 0.6818246770584904, joint_3.0: 0.5113685077938678,
  joint_12.0: 1.19, joint_13.0: 0.5967230775613976, joint_14.0: 0.4450846163420965, joint_15.0: 0.4450846163420965,
  joint_4.0: 0.0, joint_5.0: 0.695975439771995, joint_6.0: 0.695975439771995, joint_7.0: 0.5219815798289963, joint_8.0: 0.0,
  joint_9.0: 0.6818246770584904, joint_10.0: 0.6818246770584904, joint_11.0: 0.5113685077938678}
contacts:
- name: thumb
  link: link_15.0_tip
  frame: link
  point: [0.00965964678626042, -0.006965424800257939, 0.001474476624650631]
  normal: [0.8049705655216999, -0.5804520666881597, 0.12287305205421893]
- name: index
  link: link_3.0_tip
  frame: link
  point: [0.011816910075408665, 0.0010339195115772323, 0.0018142895891466732]
  normal: [0.984742506284052, 0.08615995929810219, 0.15119079909555588]
- name: middle
  link: link_7.0_tip
  frame: link
  point: [0.01180234662449945, -3.543264972207947e-18, 0.002169012253346316]
  normal: [0.9835288853749542, -2.1915924592103372e-16, 0.18075102111219246]
- name: ring
  link: link_11.0_tip
  frame: link
  point: [0.011816910075408646, -0.0010339195115772306, 0.0018142895891466672]
  normal: [0.984742506284052, -0.08615995929810262, 0.15119079909555586]
contact_stiffness: {normal: 2000.0, tangential: 1000.0}
object:
  pose:
    position: [0.09, 0.0, 0.01]
    rpy: [1.5707963267948966, 0.0, 0.0]
  shape: {type: cylinder, radius: 0.035, length: 0.2}
preload: {squeeze: 2.0}
joint_stiffness: 2.0
actuation: soft_synergy
synergies:
  names: [close_all]
  matrix: {joint_1.0: 0.4, joint_2.0: 0.4, joint_3.0: 0.3, joint_5.0: 0.4, joint_6.0: 0.4, joint_7.0: 0.3, joint_9.0: 0.4,
    joint_10.0: 0.4, joint_11.0: 0.3, joint_13.0: 0.2, joint_14.0: 0.3, joint_15.0: 0.3}
  stiffness: 5.0
