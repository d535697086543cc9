# Made by `graspkit close configs/open/alex_psyonic_pinch.yaml --mode freeze` (graspkit 0.1.0): the
# hand closed from that config's joints (t = 0.678042, sigma = [0.678042]); contacts found on both
# surfaces, in link frames (gaps: thumb 3.5e-08 mm, index 3.95e-11 mm). Stopped joints:
# Right_thumb_q1 (contact thumb), Right_thumb_q2 (contact thumb), Right_index_q1 (contact index).
name: Alex PSYONIC right hand alone, thumb-index pinch of a sphere (closed from geometry)
hand: {model: alex_psyonic_hands, root_link: RightPsyonicAbilityBaseLink}
joints: {Right_index_q1: 0.8780415158266488, Right_middle_q1: 0.0, Right_pinky_q1: 0.0, Right_ring_q1: 0.0, Right_thumb_q1: -0.8645326882283559,
  Right_thumb_q2: 0.4987196129370135}
contacts:
- name: thumb
  link: Right_thumb_L2
  model: soft_finger
  frame: link
  point: [0.04861876531430105, 0.027741777283789033, 0.0029558818453687893]
  normal: [-0.22979065682959832, 0.9647347763993529, 0.12838639039833336]
- name: index
  link: Right_index_L2
  model: soft_finger
  frame: link
  point: [0.03180000185967428, -0.013500000350163925, 0.0057000000961484575]
  normal: [0.23572966872329057, 0.3391346158154474, 0.9107245662873695]
contact_stiffness: {normal: 2000.0, tangential: 1000.0, torsional: 0.05}
object:
  pose:
    position: [-0.0415, 0.0487, 0.105]
  shape: {type: sphere, radius: 0.016}
preload: {squeeze: 1.0}
joint_stiffness: 0.5
actuation: elastic
closing:
  direction: {Right_index_q1: 1.0, Right_thumb_q1: -1.0, Right_thumb_q2: 0.6}
