# The right PSYONIC Ability hand of Alex (example-robot-data alex_psyonic_hands), alone: thumb and
# index pinch a 16 mm sphere. The URDF's <mimic> tags name 'index_q1' for 'Right_index_q1' (and so
# on); graspkit reads them with the follower's prefix (a warning says so), so each finger's second
# joint follows its first. `graspkit close` moves index and thumb along closing.direction.
name: "Alex PSYONIC right hand alone, thumb-index pinch of a sphere (closed from geometry)"
hand: {model: alex_psyonic_hands, root_link: RightPsyonicAbilityBaseLink}
joints: {Right_index_q1: 0.2, Right_thumb_q1: -0.2, Right_thumb_q2: 0.1}
contacts:
  - {name: thumb, link: Right_thumb_L2, model: soft_finger}
  - {name: index, link: Right_index_L2, model: soft_finger}
contact_stiffness: {normal: 2000.0, tangential: 1000.0, torsional: 0.05}
object:
  pose: {position: [-0.0415, 0.0487, 0.105]}
  shape: {type: sphere, radius: 0.016}
preload: {squeeze: 1.0}      # [N]
joint_stiffness: 0.5         # k_q [N·m/rad]
actuation: elastic
closing:
  direction: {Right_index_q1: 1.0, Right_thumb_q1: -1.0, Right_thumb_q2: 0.6}
