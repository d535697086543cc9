# Talos left gripper (example-robot-data talos_left_arm.urdf): the three fingertip links (fixed to the
# last arm link) hold a box, 5 N squeeze along the normals. The squeeze cancels on one rigid body, so
# Q and U are round-off (1e-15) that must count as zero: the FGM is full rank and the task subspaces
# are computed (issue #13, numerics (a)). Points: the fingertip link origins at q = 0 [m].
name: Talos gripper, three fingertips on a box, 5 N squeeze
hand: talos_left_arm
contacts:
  - {name: t1, link: gripper_left_fingertip_1_link, frame: world, point: [0.0369, 0.1876, -0.7046], normal: [0, -1, 0]}
  - {name: t2, link: gripper_left_fingertip_2_link, frame: world, point: [-0.0271, 0.1876, -0.7046], normal: [0, -1, 0]}
  - {name: t3, link: gripper_left_fingertip_3_link, frame: world, point: [0.0049, 0.0854, -0.7046], normal: [0, 1, 0]}
contact_stiffness: 1000.0       # N/m
object:
  shape: {type: box, size: [0.08, 0.1, 0.04]}
preload: {squeeze: 5.0}         # N
joint_stiffness: 10.0           # N*m/rad
