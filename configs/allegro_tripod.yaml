# Made by `graspkit close configs/open/allegro_tripod.yaml --mode freeze --synergy 1` (graspkit
# 0.1.0): the hand closed from that config's joints (t = 0.555717, sigma = [0.555717, 0]); contacts
# found on both surfaces, in link frames (gaps: thumb 6.94e-15 mm, index 2.08e-14 mm, middle
# 2.08e-14 mm). Stopped joints: joint_13.0 (contact thumb), joint_14.0 (contact thumb), joint_15.0
# (contact thumb), joint_1.0 (contact index), joint_2.0 (contact index), joint_3.0 (contact index),
# joint_5.0 (contact middle), joint_6.0 (contact middle), joint_7.0 (contact middle).
name: Allegro right hand, tripod grasp of a sphere (soft synergies, closed from geometry)
hand: allegro_right_hand
joints: {joint_0.0: 0.0, joint_1.0: 0.721809588025268, joint_2.0: 0.721809588025268, joint_3.0: 0.3663571910189509,
  joint_12.0: 1.19, joint_13.0: 0.647414983204984, joint_14.0: 0.371122474807476, joint_15.0: 0.371122474807476,
  joint_4.0: 0.0, joint_5.0: 0.7222866130792536, joint_6.0: 0.7222866130792536, joint_7.0: 0.36671495980944024,
  joint_8.0: 0.0, joint_9.0: 0.22228661307925363, joint_10.0: 0.22228661307925363, joint_11.0: 0.1667149598094402}
contacts:
- name: thumb
  link: link_15.0_tip
  model: hard_finger
  frame: link
  point: [0.010929146479930993, -0.0034475379826380526, 0.0035592469819443716]
  normal: [0.9107622066609156, -0.2872948318865045, 0.29660391516203044]
- name: index
  link: link_3.0_tip
  model: hard_finger
  frame: link
  point: [0.00991820007855923, -0.005188947154574995, 0.004324827699307355]
  normal: [0.8265166732132679, -0.4324122628812486, 0.3604023082756124]
- name: middle
  link: link_7.0_tip
  model: hard_finger
  frame: link
  point: [0.009965995180715014, 0.005077456647398851, 0.004347226018020076]
  normal: [0.8304995983929168, 0.42312138728323684, 0.362268834835006]
contact_stiffness: {normal: 2000.0, tangential: 1000.0}
object:
  pose:
    position: [0.10772, 0.02196, 0.00975]
  shape: {type: sphere, radius: 0.0399}
preload:
  squeeze: 2.0
  external_wrench: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
friction: 0.5                # mu of the fingertips (graspkit forces, quality); --mu overrides
joint_stiffness: 2.0
actuation: soft_synergy
synergies:
  names: [close_all, thumb_opposition]
  matrix:
    joint_1.0: [0.4, 0.0]
    joint_2.0: [0.4, 0.0]
    joint_3.0: [0.3, 0.0]
    joint_5.0: [0.4, 0.0]
    joint_6.0: [0.4, 0.0]
    joint_7.0: [0.3, 0.0]
    joint_9.0: [0.4, 0.0]
    joint_10.0: [0.4, 0.0]
    joint_11.0: [0.3, 0.0]
    joint_12.0: [0.0, 0.6]
    joint_13.0: [0.2, 0.5]
    joint_14.0: [0.3, 0.2]
    joint_15.0: [0.3, 0.2]
  stiffness: 5.0
closing: {synergy: 1}
