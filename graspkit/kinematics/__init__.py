"""Kinematics: the only subpackage that imports Pinocchio. Poses and adjoints (``spatial``), hands
loaded from URDF (``hand``), contact models (``contacts``), grasps and their linearisation
(``grasp``: G, G_t, J, Q, U in object contact frames).
"""
