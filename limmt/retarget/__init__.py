"""Retargeting human motion to the robot: skeletons, forward kinematics, mapping tables, whole-body IK (placo) and
ground alignment. The human importers (AMASS, LaFAN1, PHUMA SMPL-X) build on it."""
