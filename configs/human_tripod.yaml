# Made by `graspkit close configs/open/human_tripod.yaml --mode freeze` (graspkit 0.1.0): the hand
# closed from that config's joints (t = 0.369628, sigma = [-0.369628, 0]); contacts found on both
# surfaces, in link frames (gaps: thumb 1.73e-14 mm, index 4.22e-08 mm, middle 3.47e-15 mm). Stopped
# joints: middle_2 (contact middle), middle_3 (contact middle), middle_4 (contact middle), index_1
# (contact index), index_2 (contact index), index_3 (contact index), index_4 (contact index),
# thumb_1 (contact thumb), thumb_2 (contact thumb), thumb_3 (contact thumb), thumb_4 (contact
# thumb).
name: Human hand tripod (thumb, index, middle) on a small sphere, 2 Santello synergies
hand: human_paradigmatic
joints: {thumb_1: -0.9691987316230884, thumb_2: 1.7166932264960346, thumb_3: -0.45989447433693714, thumb_4: 0.10048832920714315,
  index_1: 0.440441467082022, index_2: 0.48831235218778657, index_3: 1.080609341411056, index_4: 0.7204055609407041,
  middle_1: 0.0, middle_2: 0.5224177227616442, middle_3: 1.075555113554701, middle_4: 0.7170364090364674, ring_1: -0.1888988337146573,
  ring_2: 0.6568447653941327, ring_3: 1.3196271215362203, ring_4: 0.8797517476908137, little_1: -0.4680184648546204,
  little_2: 0.8991252358293697, little_3: 1.2230768566685941, little_4: 0.8153842377790628}
link_geometry:
  thumb_tip:
    type: sphere
    radius: 0.008
    position: [-0.008, 0.0, 0.0]
  index_tip:
    type: sphere
    radius: 0.008
    position: [-0.008, 0.0, 0.0]
  middle_tip:
    type: sphere
    radius: 0.008
    position: [-0.008, 0.0, 0.0]
contacts:
- name: thumb
  link: thumb_tip
  model: soft_finger
  frame: link
  point: [-0.003032163411590618, 0.002138884708057964, 0.005894554422218618]
  normal: [0.6209795735511712, 0.2673605885072457, 0.736819302777326]
- name: index
  link: index_tip
  model: soft_finger
  frame: link
  point: [-0.0029403132307170006, 0.0060944349285242455, -0.0011213533669762396]
  normal: [0.6324608428256128, 0.7618043620487822, -0.14016917013296382]
- name: middle
  link: middle_tip
  model: soft_finger
  frame: link
  point: [-0.0048730654316602225, 0.00693391527961412, 0.002478527607361962]
  normal: [0.3908668210424739, 0.8667394099517658, 0.30981595092024494]
contact_stiffness: {normal: 2000.0, tangential: 1000.0, torsional: 0.05}
object:
  pose:
    position: [-0.0181, 0.0712, -0.0518]
  shape: {type: sphere, radius: 0.0246}
preload: {squeeze: 2.0}
friction: 0.5                # mu of the fingertip pads (graspkit forces, quality); --mu overrides
torsional_friction: 0.005    # soft fingers: |m_n| <= 0.005 m * f_n
joint_stiffness: 0.5
actuation: soft_synergy
synergies: {set: santello, count: 2, stiffness: 1.0}
closing:
  rates: [-1.0, 0.0]
