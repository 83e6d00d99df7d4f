# LaFAN1 BVH skeleton (and BVH files mapped onto it) → G1; built as smpl.yaml (see limmt/retarget/mapping.py).
# LeftShoulder/RightShoulder are the clavicles, LeftArm/RightArm the shoulder joints. The shoulders sit where the
# robot's torso puts them, 2 cm further out (clearance), so arms hanging at the sides pass the G1's hip motors.
skeleton: lafan1
root_body: pelvis
root_joint: Hips
legs: [[LeftUpLeg, LeftFoot], [RightUpLeg, RightFoot]]
positions:
  - {body: left_hip_roll_link, joint: LeftUpLeg, start: pelvis, weight: 5, scale: leg}
  - {body: right_hip_roll_link, joint: RightUpLeg, start: pelvis, weight: 5, scale: leg}
  - {body: left_knee_link, joint: LeftLeg, start: left_hip_roll_link, weight: 10, scale: leg}
  - {body: right_knee_link, joint: RightLeg, start: right_hip_roll_link, weight: 10, scale: leg}
  - {body: left_ankle_roll_link, joint: LeftFoot, start: left_knee_link, weight: 50, scale: leg}
  - {body: right_ankle_roll_link, joint: RightFoot, start: right_knee_link, weight: 50, scale: leg}
  - {body: left_shoulder_roll_link, joint: LeftArm, start: pelvis, weight: 5,
     scale: robot, frame: torso_link, clearance: [0, 0.02, 0]}
  - {body: right_shoulder_roll_link, joint: RightArm, start: pelvis, weight: 5,
     scale: robot, frame: torso_link, clearance: [0, -0.02, 0]}
  - {body: left_elbow_link, joint: LeftForeArm, start: left_shoulder_roll_link, weight: 10}
  - {body: right_elbow_link, joint: RightForeArm, start: right_shoulder_roll_link, weight: 10}
  - {body: left_wrist_yaw_link, joint: LeftHand, start: left_elbow_link, weight: 10}
  - {body: right_wrist_yaw_link, joint: RightHand, start: right_elbow_link, weight: 10}
orientations:
  - {body: pelvis, axes: {y: [RightUpLeg, LeftUpLeg], z: [Hips, Spine]}, weight: 10}
  - {body: torso_link, axes: {y: [RightShoulder, LeftShoulder], z: [Spine2, Neck]}, weight: 5}
  - {body: left_ankle_roll_link, axes: {x: [LeftFoot, LeftToe], y: [RightUpLeg, LeftUpLeg]}, weight: 10}
  - {body: right_ankle_roll_link, axes: {x: [RightFoot, RightToe], y: [RightUpLeg, LeftUpLeg]}, weight: 10}
posture_weight: 0.001
