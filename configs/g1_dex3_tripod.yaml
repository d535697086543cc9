# Made by `graspkit close configs/open/g1_dex3_tripod.yaml --mode freeze` (graspkit 0.1.0): the hand
# closed from that config's joints (t = 0.726521, sigma = [0.726521]); contacts found on both
# surfaces, in link frames (gaps: thumb 1.04e-14 mm, index 5.84e-08 mm, middle 6.94e-15 mm). Stopped
# joints: right_hand_middle_0_joint (contact middle), right_hand_middle_1_joint (contact middle),
# right_hand_index_0_joint (contact index), right_hand_index_1_joint (contact index),
# right_hand_thumb_1_joint (contact thumb), right_hand_thumb_2_joint (contact thumb).
name: Unitree G1 right Dex3 hand alone, tripod grasp of a sphere (closed from geometry)
hand: {model: g1_29dof_with_hand_rev_1_0, root_link: right_hand_palm_link}
joints: {right_hand_index_0_joint: 0.5467725042278729, right_hand_index_1_joint: 0.5467725042278729, right_hand_middle_0_joint: 0.5463684491963949,
  right_hand_middle_1_joint: 0.5463684491963949, right_hand_thumb_0_joint: 0.0, right_hand_thumb_1_joint: -0.36326052374630535,
  right_hand_thumb_2_joint: -0.7265210474926107}
contacts:
- name: thumb
  link: right_hand_thumb_2_link
  frame: link
  point: [0.002398732365029238, 0.04918711979370095, -6.205699809042671e-07]
  normal: [0.7494499507241608, 0.6620610024247439, 2.0685666030503884e-05]
- name: index
  link: right_hand_index_1_link
  frame: link
  point: [0.034910210461308565, 0.0051915183257962355, -0.009334742520108087]
  normal: [0.2366148617274596, 0.732048095124731, -0.6388419159963974]
- name: middle
  link: right_hand_middle_1_link
  frame: link
  point: [0.03519285499951816, 0.005171981600498582, 0.009307297644940699]
  normal: [0.22678190567052, 0.7343577290882626, 0.6397567451686441]
contact_stiffness: {normal: 2000.0, tangential: 1000.0}
object:
  pose:
    position: [0.112, 0.072, 0.0]
  shape: {type: sphere, radius: 0.03}
preload: {squeeze: 1.0}
joint_stiffness: 1.0
actuation: elastic
closing:
  direction: {right_hand_index_0_joint: 1.0, right_hand_index_1_joint: 1.0, right_hand_middle_0_joint: 1.0, right_hand_middle_1_joint: 1.0,
    right_hand_thumb_1_joint: -0.5, right_hand_thumb_2_joint: -1.0}
