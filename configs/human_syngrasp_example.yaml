# SynGrasp's basic example grasp (examples/Basic/example.m) on the paradigmatic human hand, in SI units.
# SGparadigmatic -> SGsantelloSynergies -> SGdefineSynergies(S(:,1:4), qm) -> SGmoveHand(qm) ->
# SGaddFtipContact(hard finger, fingers 1:5) -> SGmakeObject: the object frame sits at the contacts'
# centroid (identity rotation); each normal points from its contact toward that centre. No preload.
# SynGrasp's unit stiffnesses are in mm units: 1 N/mm = 1000 N/m, 1 N*mm/rad = 0.001 N*m/rad.
name: SynGrasp paradigmatic hand, example.m grasp (5 hard-finger tips, 4 Santello synergies)
hand: human_paradigmatic
joints:   # the Santello mean posture qm [rad]
  thumb_1: -0.9825865684823639
  thumb_2: 1.7595678201068148
  thumb_3: -0.4304627215599208
  thumb_4: 0.0915916834713841
  index_1: 0.45333636760190343
  index_2: 0.46653204003106585
  index_3: 1.059788503913098
  index_4: 0.7065256692753987
  middle_1: 0.0
  middle_2: 0.4953975734698601
  middle_3: 1.0600668962198414
  middle_4: 0.7067112641465609
  ring_1: -0.22291111676501238
  ring_2: 0.5913906823295481
  ring_3: 1.2681464016582231
  ring_4: 0.8454309344388153
  little_1: -0.5282730623203653
  little_2: 0.8393884488817642
  little_3: 1.1513236485495593
  little_4: 0.7675490990330395
contacts:   # at the fingertip link origins, points and normals in world coordinates [m]
  - {name: thumb, link: thumb_tip, frame: world, model: hard_finger,
     point: [-0.0364407287591067, 0.0464724233005936, -0.0487885545589226],
     normal: [0.637977573981405, 0.754518494348803, -0.153904050571831]}
  - {name: index, link: index_tip, frame: world, model: hard_finger,
     point: [-0.0350187102842649, 0.0956174864330797, -0.05844363061971],
     normal: [0.830546120150436, -0.547925138210732, 0.0998558221627988]}
  - {name: middle, link: middle_tip, frame: world, model: hard_finger,
     point: [-0.00800000000000001, 0.0978885777340184, -0.0671073881057632],
     normal: [-0.0555962738055203, -0.852216837214081, 0.520226409083363]}
  - {name: ring, link: ring_tip, frame: world, model: hard_finger,
     point: [0.0098970040440548, 0.0813687129786297, -0.0557294378170162],
     normal: [-0.989679755048011, -0.141922852923655, 0.0197961174506534]}
  - {name: little, link: little_tip, frame: world, model: hard_finger,
     point: [0.0232779398737829, 0.0717627473129356, -0.0466625435935469],
     normal: [-0.946735626054184, 0.199598006785853, -0.252690106745211]}
contact_stiffness: 1000.0     # K_c = 1 N/mm per direction
object:
  shape: {type: sphere, radius: 0.03}   # for display only; {B} defaults to the contacts' centroid
joint_stiffness: 0.001        # K_q = 1 N*mm/rad per joint
actuation: soft_synergy
synergies: {set: santello, count: 4, stiffness: 0.001}   # first 4 Santello synergies, K_sigma = 0.001
