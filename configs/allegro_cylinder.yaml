# Made by `graspkit close configs/open/allegro_cylinder.yaml --mode freeze` (graspkit 0.1.0): the
# hand closed from that config's joints (t = 1.73994, sigma = [1.73994]); contacts found on both
# surfaces, in link frames (gaps: thumb 2.78e-14 mm, index 0 mm, middle 0 mm, ring 0 mm). Stopped
# joints: joint_13.0 (contact thumb), joint_14.0 (contact thumb), joint_15.0 (contact thumb),
# joint_1.0 (contact index), joint_2.0 (contact index), joint_3.0 (contact index), joint_9.0
# (contact ring), joint_10.0 (contact ring), joint_11.0 (contact ring), joint_5.0 (contact middle),
# joint_6.0 (contact middle), joint_7.0 (contact middle).
name: Allegro right hand, four-finger grasp of a cylinder (closed from geometry)
hand: allegro_right_hand
joints: {joint_0.0: 0.0, joint_1.0: 0.6818246770584905, joint_2.0: 0.6818246770584905, joint_3.0: 0.5113685077938678,
  joint_12.0: 1.19, joint_13.0: 0.5967230775613978, joint_14.0: 0.44508461634209656, joint_15.0: 0.44508461634209656,
  joint_4.0: 0.0, joint_5.0: 0.695975439771995, joint_6.0: 0.695975439771995, joint_7.0: 0.5219815798289963, joint_8.0: 0.0,
  joint_9.0: 0.6818246770584905, joint_10.0: 0.6818246770584905, joint_11.0: 0.5113685077938678}
contacts:
- name: thumb
  link: link_15.0_tip
  frame: link
  point: [0.009659646786260422, -0.006965424800257931, 0.0014744766246506298]
  normal: [0.8049705655216999, -0.5804520666881596, 0.1228730520542191]
- name: index
  link: link_3.0_tip
  frame: link
  point: [0.011816910075408632, 0.0010339195115772293, 0.001814289589146667]
  normal: [0.984742506284052, 0.08615995929810234, 0.15119079909555616]
- name: middle
  link: link_7.0_tip
  frame: link
  point: [0.01180234662449945, 0.0, 0.002169012253346316]
  normal: [0.9835288853749542, -6.043665620953923e-17, 0.18075102111219246]
- name: ring
  link: link_11.0_tip
  frame: link
  point: [0.011816910075408625, -0.0010339195115772288, 0.0018142895891466648]
  normal: [0.984742506284052, -0.08615995929810247, 0.1511907990955562]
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
