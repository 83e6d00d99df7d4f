# The 29-DoF Unitree G1 as limmt uses it: joints in MuJoCo qpos order (qpos[7:]).
# Position ranges (rad) are those of unitreerobotics/unitree_mujoco g1_29dof.xml; velocity limits (rad/s) and effort
# limits (N·m) are those of unitreerobotics/unitree_ros g1_description/g1_29dof_rev_1_0.urdf (the MJCF carries none).
name: g1
description: Unitree G1, 29 actuated joints and a floating base
root_body: pelvis
mjcf: g1.xml          # the robot alone (MuJoCo; Pinocchio and placo get a URDF generated from it)
scene: scene.xml      # the robot on a floor, with light and a tracking camera
feet:
  left: {body: left_ankle_roll_link, sole_geoms: [left_sole_0, left_sole_1, left_sole_2, left_sole_3]}
  right: {body: right_ankle_roll_link, sole_geoms: [right_sole_0, right_sole_1, right_sole_2, right_sole_3]}
# Bodies whose world positions tracking metrics compare (keypoint errors, MPKPE).
key_bodies: [pelvis, left_hip_roll_link, left_knee_link, left_ankle_roll_link, right_hip_roll_link, right_knee_link,
             right_ankle_roll_link, torso_link, left_shoulder_roll_link, left_elbow_link, left_wrist_yaw_link,
             right_shoulder_roll_link, right_elbow_link, right_wrist_yaw_link]
joints:
  - {name: left_hip_pitch_joint,       lower: -2.5307,   upper: 2.8798,  velocity_limit: 32, effort_limit: 88}
  - {name: left_hip_roll_joint,        lower: -0.5236,   upper: 2.9671,  velocity_limit: 20, effort_limit: 139}
  - {name: left_hip_yaw_joint,         lower: -2.7576,   upper: 2.7576,  velocity_limit: 32, effort_limit: 88}
  - {name: left_knee_joint,            lower: -0.087267, upper: 2.8798,  velocity_limit: 20, effort_limit: 139}
  - {name: left_ankle_pitch_joint,     lower: -0.87267,  upper: 0.5236,  velocity_limit: 30, effort_limit: 35}
  - {name: left_ankle_roll_joint,      lower: -0.2618,   upper: 0.2618,  velocity_limit: 30, effort_limit: 35}
  - {name: right_hip_pitch_joint,      lower: -2.5307,   upper: 2.8798,  velocity_limit: 32, effort_limit: 88}
  - {name: right_hip_roll_joint,       lower: -2.9671,   upper: 0.5236,  velocity_limit: 20, effort_limit: 139}
  - {name: right_hip_yaw_joint,        lower: -2.7576,   upper: 2.7576,  velocity_limit: 32, effort_limit: 88}
  - {name: right_knee_joint,           lower: -0.087267, upper: 2.8798,  velocity_limit: 20, effort_limit: 139}
  - {name: right_ankle_pitch_joint,    lower: -0.87267,  upper: 0.5236,  velocity_limit: 30, effort_limit: 35}
  - {name: right_ankle_roll_joint,     lower: -0.2618,   upper: 0.2618,  velocity_limit: 30, effort_limit: 35}
  - {name: waist_yaw_joint,            lower: -2.618,    upper: 2.618,   velocity_limit: 32, effort_limit: 88}
  - {name: waist_roll_joint,           lower: -0.52,     upper: 0.52,    velocity_limit: 30, effort_limit: 35}
  - {name: waist_pitch_joint,          lower: -0.52,     upper: 0.52,    velocity_limit: 30, effort_limit: 35}
  - {name: left_shoulder_pitch_joint,  lower: -3.0892,   upper: 2.6704,  velocity_limit: 37, effort_limit: 25}
  - {name: left_shoulder_roll_joint,   lower: -1.5882,   upper: 2.2515,  velocity_limit: 37, effort_limit: 25}
  - {name: left_shoulder_yaw_joint,    lower: -2.618,    upper: 2.618,   velocity_limit: 37, effort_limit: 25}
  - {name: left_elbow_joint,           lower: -1.0472,   upper: 2.0944,  velocity_limit: 37, effort_limit: 25}
  - {name: left_wrist_roll_joint,      lower: -1.97222,  upper: 1.97222, velocity_limit: 37, effort_limit: 25}
  - {name: left_wrist_pitch_joint,     lower: -1.61443,  upper: 1.61443, velocity_limit: 22, effort_limit: 5}
  - {name: left_wrist_yaw_joint,       lower: -1.61443,  upper: 1.61443, velocity_limit: 22, effort_limit: 5}
  - {name: right_shoulder_pitch_joint, lower: -3.0892,   upper: 2.6704,  velocity_limit: 37, effort_limit: 25}
  - {name: right_shoulder_roll_joint,  lower: -2.2515,   upper: 1.5882,  velocity_limit: 37, effort_limit: 25}
  - {name: right_shoulder_yaw_joint,   lower: -2.618,    upper: 2.618,   velocity_limit: 37, effort_limit: 25}
  - {name: right_elbow_joint,          lower: -1.0472,   upper: 2.0944,  velocity_limit: 37, effort_limit: 25}
  - {name: right_wrist_roll_joint,     lower: -1.97222,  upper: 1.97222, velocity_limit: 37, effort_limit: 25}
  - {name: right_wrist_pitch_joint,    lower: -1.61443,  upper: 1.61443, velocity_limit: 22, effort_limit: 5}
  - {name: right_wrist_yaw_joint,      lower: -1.61443,  upper: 1.61443, velocity_limit: 22, effort_limit: 5}
# Reduced joint sets other tools use, named by what they leave out of the full order above.
variants:
  23dof:
    # PHUMA's PhySINK retargets and GMT use the G1 with its wrists fixed.
    without: [left_wrist_roll_joint, left_wrist_pitch_joint, left_wrist_yaw_joint,
              right_wrist_roll_joint, right_wrist_pitch_joint, right_wrist_yaw_joint]
