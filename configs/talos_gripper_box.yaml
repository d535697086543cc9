# Made by `graspkit close configs/open/talos_gripper_box.yaml --mode freeze` (graspkit 0.1.0): the
# hand closed from that config's joints (t = 0.361464, sigma = [0.361464]); contacts found on both
# surfaces, in link frames (gaps: double_1 2e-09 mm, double_2 2e-09 mm, single 0 mm). Stopped
# joints: gripper_right_joint (contact double_1).
name: Talos right gripper alone on a box (closed from geometry)
hand: {model: talos_full_v2, root_link: gripper_right_base_link}
joints: {gripper_right_joint: -0.36146419001583624}
contacts:
- name: double_1
  link: gripper_right_fingertip_1_link
  frame: link
  point: [0.007957746274769306, -0.005000285806270162, -0.0030996163841336966]
  normal: [-4.9106591350007985e-29, -1.0, 0.0]
- name: double_2
  link: gripper_right_fingertip_2_link
  frame: link
  point: [0.007957746274769306, -0.005000285806270162, -0.0030996163841336966]
  normal: [-4.9106591350007985e-29, -1.0, 0.0]
- name: single
  link: gripper_right_fingertip_3_link
  frame: link
  point: [0.00795774627476931, -0.005000285804271701, -0.0030996163841336974]
  normal: [-1.9345820294108728e-13, -1.0, 0.0]
contact_stiffness: {normal: 5000.0, tangential: 2000.0}
object:
  pose:
    position: [0.0, 0.0, -0.125]
  shape:
    type: box
    size: [0.09, 0.04, 0.03]
preload: {squeeze: 0.0}
joint_stiffness: 5.0
actuation: elastic
closing:
  direction: {gripper_right_joint: -1.0}
