# SMPL-family skeletons (AMASS SMPL+H / SMPL-X, PHUMA SMPL-X) → G1. See limmt/retarget/mapping.py for how targets are
# built: positions chain from the pelvis, legs at the leg ratio (planted feet stay planted), arms bone by bone;
# orientations from joint positions (pelvis from its hips and spine1, torso from the collars and neck, feet from
# ankle→toe with the hip line), so no per-dataset quaternion offsets. Bodies follow GMR's smplx_to_g1 choice of links.
# The shoulders sit where the robot's torso puts them, 2 cm further out (clearance), so arms hanging at the sides pass
# the G1's hip motors.
skeleton: smpl
root_body: pelvis
root_joint: pelvis
legs: [[left_hip, left_ankle], [right_hip, right_ankle]]
positions:
  - {body: left_hip_roll_link, joint: left_hip, start: pelvis, weight: 5, scale: leg}
  - {body: right_hip_roll_link, joint: right_hip, start: pelvis, weight: 5, scale: leg}
  - {body: left_knee_link, joint: left_knee, start: left_hip_roll_link, weight: 10, scale: leg}
  - {body: right_knee_link, joint: right_knee, start: right_hip_roll_link, weight: 10, scale: leg}
  - {body: left_ankle_roll_link, joint: left_ankle, start: left_knee_link, weight: 50, scale: leg}
  - {body: right_ankle_roll_link, joint: right_ankle, start: right_knee_link, weight: 50, scale: leg}
  - {body: left_shoulder_roll_link, joint: left_shoulder, start: pelvis, weight: 5,
     scale: robot, frame: torso_link, clearance: [0, 0.02, 0]}
  - {body: right_shoulder_roll_link, joint: right_shoulder, start: pelvis, weight: 5,
     scale: robot, frame: torso_link, clearance: [0, -0.02, 0]}
  - {body: left_elbow_link, joint: left_elbow, start: left_shoulder_roll_link, weight: 10}
  - {body: right_elbow_link, joint: right_elbow, start: right_shoulder_roll_link, weight: 10}
  - {body: left_wrist_yaw_link, joint: left_wrist, start: left_elbow_link, weight: 10}
  - {body: right_wrist_yaw_link, joint: right_wrist, start: right_elbow_link, weight: 10}
orientations:
  - {body: pelvis, axes: {y: [right_hip, left_hip], z: [pelvis, spine1]}, weight: 10}
  - {body: torso_link, axes: {y: [right_collar, left_collar], z: [spine3, neck]}, weight: 5}
  - {body: left_ankle_roll_link, axes: {x: [left_ankle, left_foot], y: [right_hip, left_hip]}, weight: 10}
  - {body: right_ankle_roll_link, axes: {x: [right_ankle, right_foot], y: [right_hip, left_hip]}, weight: 10}
posture_weight: 0.001
