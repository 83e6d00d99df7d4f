<!--
  limmt's description of the 29-DoF Unitree G1 (nq 36, nv 35, nu 29).

  Kinematics and inertia (body offsets, joint axes and ranges, masses, inertias) follow Unitree's published model,
  unitreerobotics/unitree_mujoco unitree_robots/g1/g1_29dof.xml (BSD-3-Clause), with its body and joint names and
  order. Collision geometry is primitives fitted to the convex hulls of Unitree's link meshes (MuJoCo collides a mesh
  as its hull), so nothing here needs mesh files: a capsule along each link (two for the hip-pitch and hip-roll links,
  motor and strut), boxes for the pelvis and the waist support, and two capsules side by side for the torso, whose
  hull is rounded at the front and back corners and narrows towards the waist and the neck. The feet keep Unitree's
  four contact spheres (r = 5 mm), so the sole sits 0.035 m below the ankle-roll origin as on the real robot.

  The primitives were fitted (least squares between primitive and hull surfaces, then radii tuned by a few mm) so that
  limmt.robot.reference.self_contacts agrees with Unitree's mesh model (g1_29dof.xml): rank correlation of the
  per-frame summed depth >= 0.9 on random in-range poses and on real retargets, and no frame where the meshes are
  more than 1 cm deep while the primitives see nothing (tests/robot/test_collision_model.py). A single torso box
  reached past the hull's rounded corners, so arms and wrists brushing the flank counted centimetres the meshes do not
  see; its upper corners met the upper arm at the zero pose, which is why the torso-shoulder pairs used to be
  excluded, hiding an upper arm pushed into the chest. The two torso capsules clear the arm at rest (as the hull
  does), so those pairs collide now.

  Collision bits: the floor (scene.xml) and the sole spheres are contype 1; links are contype 2 and collide with the
  floor and each other; the foot plates (contype 4) collide with links and each other but not the floor, so floor
  contact and penetration come from the sole spheres alone. The hand capsules (class hand: contype 0, conaffinity 1)
  touch the floor only: Unitree's model leaves the rubber hands out of self collision, and hands brushing the thighs
  (every walk) would otherwise be most of what limmt counts and the meshes do not. Parent-child pairs are filtered by
  MuJoCo; the pairs listed under <contact> overlap as primitives in ordinary poses where the meshes do not touch.

  Motors carry the effort limits of robots/g1/robot.yaml. The 23-DoF variant (no wrist joints) is derived from this
  file at load time (limmt.robot_model), not kept as a second copy.
-->
<mujoco model="g1_29dof">
  <compiler angle="radian" autolimits="true" inertiafromgeom="false"/>
  <option timestep="0.002"/>

  <default>
    <joint damping="0.05" armature="0.01" frictionloss="0.2"/>
    <default class="body">
      <geom contype="2" conaffinity="3" rgba="0.36 0.39 0.44 1"/>
    </default>
    <default class="sole">
      <geom contype="1" conaffinity="1" rgba="0.85 0.33 0.2 1"/>
    </default>
    <default class="foot">
      <geom contype="4" conaffinity="6" rgba="0.3 0.3 0.32 1"/>
    </default>
    <default class="hand">
      <geom contype="0" conaffinity="1" rgba="0.36 0.39 0.44 1"/>
    </default>
  </default>

  <worldbody>
    <body name="pelvis">
      <inertial pos="0 0 -0.07605" quat="1 0 -0.000399148 0" mass="3.813" diaginertia="0.010549 0.0093089 0.0079184"/>
      <freejoint name="floating_base_joint"/>
      <geom name="pelvis" class="body" type="box" size="0.0597796 0.0677686 0.0621208" pos="0.0016516 7.82716e-06 -0.0898847"/>
      <site name="imu" pos="0 0 0"/>
      <body name="left_hip_pitch_link" pos="0 0.064452 -0.1027">
        <inertial pos="0.002741 0.047791 -0.02606" quat="0.954862 0.293964 0.0302556 0.030122" mass="1.35" diaginertia="0.00181517 0.00153422 0.00116212"/>
        <joint name="left_hip_pitch_joint" axis="0 1 0" range="-2.5307 2.8798"/>
        <geom name="left_hip_pitch" class="body" type="capsule" size="0.0412" fromto="0.0011 0.0369 -0.0369 0.0022 0.0596 -0.0431"/>
        <geom name="left_hip_pitch_upper" class="body" type="capsule" size="0.0381" fromto="-0.0021 0.0291 -0.0019 -0.0033 0.0655 -0.0218"/>
        <body name="left_hip_roll_link" pos="0 0.052 -0.030465" quat="0.996179 0 -0.0873386 0">
          <inertial pos="0.029812 -0.001045 -0.087934" quat="0.977808 -1.97119e-05 0.205576 -0.0403793" mass="1.52" diaginertia="0.00254986 0.00241169 0.00148755"/>
          <joint name="left_hip_roll_joint" axis="1 0 0" range="-0.5236 2.9671"/>
          <geom name="left_hip_roll" class="body" type="capsule" size="0.0430" fromto="0.0383 -0.0088 -0.0889 0.0437 0.0010 -0.0063"/>
          <geom name="left_hip_roll_motor" class="body" type="capsule" size="0.0457" fromto="0.0172 -0.0002 -0.0889 0.0384 0.0073 -0.0857"/>
          <body name="left_hip_yaw_link" pos="0.025001 0 -0.12412">
            <inertial pos="-0.057709 -0.010981 -0.15078" quat="0.600598 0.15832 0.223482 0.751181" mass="1.702" diaginertia="0.00776166 0.00717575 0.00160139"/>
            <joint name="left_hip_yaw_joint" axis="0 0 1" range="-2.7576 2.7576"/>
            <geom name="left_hip_yaw" class="body" type="capsule" size="0.0577" fromto="-0.0745 -0.0084 -0.1761 -0.0031 -0.0005 -0.0348"/>
            <body name="left_knee_link" pos="-0.078273 0.0021489 -0.17734" quat="0.996179 0 0.0873386 0">
              <inertial pos="0.005457 0.003964 -0.12074" quat="0.923418 -0.0327699 0.0158246 0.382067" mass="1.932" diaginertia="0.0113804 0.0112778 0.00146458"/>
              <joint name="left_knee_joint" axis="0 1 0" range="-0.087267 2.8798"/>
              <geom name="left_knee" class="body" type="capsule" size="0.0434" fromto="0.0080 0.0001 -0.2662 0.0126 0.0050 -0.0097"/>
              <body name="left_ankle_pitch_link" pos="0 -9.4445e-05 -0.30001">
                <inertial pos="-0.007269 0 0.011137" quat="0.603053 0.369225 0.369225 0.603053" mass="0.074" diaginertia="1.89e-05 1.40805e-05 6.9195e-06"/>
                <joint name="left_ankle_pitch_joint" axis="0 1 0" range="-0.87267 0.5236"/>
                <geom name="left_ankle_pitch" class="body" type="capsule" size="0.0107" fromto="-0.0111 0.0002 -0.0172 0.0021 0.0003 0.0011"/>
                <body name="left_ankle_roll_link" pos="0 0 -0.017558">
                  <inertial pos="0.026505 0 -0.016425" quat="-0.000481092 0.728482 -0.000618967 0.685065" mass="0.608" diaginertia="0.00167218 0.0016161 0.000217621"/>
                  <joint name="left_ankle_roll_joint" axis="1 0 0" range="-0.2618 0.2618"/>
                  <geom name="left_sole_0" class="sole" type="sphere" size="0.005" pos="-0.05 0.025 -0.03"/>
                  <geom name="left_sole_1" class="sole" type="sphere" size="0.005" pos="-0.05 -0.025 -0.03"/>
                  <geom name="left_sole_2" class="sole" type="sphere" size="0.005" pos="0.12 0.03 -0.03"/>
                  <geom name="left_sole_3" class="sole" type="sphere" size="0.005" pos="0.12 -0.03 -0.03"/>
                  <geom name="left_foot" class="foot" type="box" size="0.09 0.035 0.015" pos="0.035 0 -0.02"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
      <body name="right_hip_pitch_link" pos="0 -0.064452 -0.1027">
        <inertial pos="0.002741 -0.047791 -0.02606" quat="0.954862 -0.293964 0.0302556 -0.030122" mass="1.35" diaginertia="0.00181517 0.00153422 0.00116212"/>
        <joint name="right_hip_pitch_joint" axis="0 1 0" range="-2.5307 2.8798"/>
        <geom name="right_hip_pitch" class="body" type="capsule" size="0.0414" fromto="0.0018 -0.0378 -0.0387 0.0019 -0.0599 -0.0422"/>
        <geom name="right_hip_pitch_upper" class="body" type="capsule" size="0.0383" fromto="-0.0022 -0.0283 -0.0020 -0.0031 -0.0642 -0.0204"/>
        <body name="right_hip_roll_link" pos="0 -0.052 -0.030465" quat="0.996179 0 -0.0873386 0">
          <inertial pos="0.029812 0.001045 -0.087934" quat="0.977808 1.97119e-05 0.205576 0.0403793" mass="1.52" diaginertia="0.00254986 0.00241169 0.00148755"/>
          <joint name="right_hip_roll_joint" axis="1 0 0" range="-2.9671 0.5236"/>
          <geom name="right_hip_roll" class="body" type="capsule" size="0.0419" fromto="0.0364 0.0094 -0.0740 0.0444 -0.0021 -0.0054"/>
          <geom name="right_hip_roll_motor" class="body" type="capsule" size="0.0493" fromto="0.0225 -0.0004 -0.0868 0.0378 -0.0010 -0.0842"/>
          <body name="right_hip_yaw_link" pos="0.025001 0 -0.12412">
            <inertial pos="-0.057709 0.010981 -0.15078" quat="0.751181 0.223482 0.15832 0.600598" mass="1.702" diaginertia="0.00776166 0.00717575 0.00160139"/>
            <joint name="right_hip_yaw_joint" axis="0 0 1" range="-2.7576 2.7576"/>
            <geom name="right_hip_yaw" class="body" type="capsule" size="0.0575" fromto="-0.0744 0.0102 -0.1760 -0.0027 0.0006 -0.0341"/>
            <body name="right_knee_link" pos="-0.078273 -0.0021489 -0.17734" quat="0.996179 0 0.0873386 0">
              <inertial pos="0.005457 -0.003964 -0.12074" quat="0.923439 0.0345276 0.0116333 -0.382012" mass="1.932" diaginertia="0.011374 0.0112843 0.00146452"/>
              <joint name="right_knee_joint" axis="0 1 0" range="-0.087267 2.8798"/>
              <geom name="right_knee" class="body" type="capsule" size="0.0433" fromto="0.0083 0.0039 -0.2648 0.0129 -0.0063 -0.0078"/>
              <body name="right_ankle_pitch_link" pos="0 9.4445e-05 -0.30001">
                <inertial pos="-0.007269 0 0.011137" quat="0.603053 0.369225 0.369225 0.603053" mass="0.074" diaginertia="1.89e-05 1.40805e-05 6.9195e-06"/>
                <joint name="right_ankle_pitch_joint" axis="0 1 0" range="-0.87267 0.5236"/>
                <geom name="right_ankle_pitch" class="body" type="capsule" size="0.0104" fromto="-0.0126 0.0003 -0.0173 0.0029 0.0000 0.0008"/>
                <body name="right_ankle_roll_link" pos="0 0 -0.017558">
                  <inertial pos="0.026505 0 -0.016425" quat="0.000481092 0.728482 0.000618967 0.685065" mass="0.608" diaginertia="0.00167218 0.0016161 0.000217621"/>
                  <joint name="right_ankle_roll_joint" axis="1 0 0" range="-0.2618 0.2618"/>
                  <geom name="right_sole_0" class="sole" type="sphere" size="0.005" pos="-0.05 0.025 -0.03"/>
                  <geom name="right_sole_1" class="sole" type="sphere" size="0.005" pos="-0.05 -0.025 -0.03"/>
                  <geom name="right_sole_2" class="sole" type="sphere" size="0.005" pos="0.12 0.03 -0.03"/>
                  <geom name="right_sole_3" class="sole" type="sphere" size="0.005" pos="0.12 -0.03 -0.03"/>
                  <geom name="right_foot" class="foot" type="box" size="0.09 0.035 0.015" pos="0.035 0 -0.02"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
      <body name="waist_yaw_link" pos="0 0 0">
        <inertial pos="0.003964 0 0.018769" quat="-0.0178291 0.628464 0.0282471 0.777121" mass="0.244" diaginertia="0.000158561 0.000124229 9.67669e-05"/>
        <joint name="waist_yaw_joint" axis="0 0 1" range="-2.618 2.618"/>
        <body name="waist_roll_link" pos="-0.0039635 0 0.035">
          <inertial pos="0 -0.000236 0.010111" quat="0.99979 0.020492 0 0" mass="0.047" diaginertia="7.515e-06 6.40206e-06 3.98394e-06"/>
          <joint name="waist_roll_joint" axis="1 0 0" range="-0.52 0.52"/>
          <body name="torso_link" pos="0 0 0.019">
            <inertial pos="0.00331658 0.000261533 0.179856" quat="0.999831 0.000376204 0.0179895 -0.00377704" mass="9.598" diaginertia="0.12407 0.111951 0.0325382"/>
            <joint name="waist_pitch_joint" axis="0 1 0" range="-0.52 0.52"/>
            <geom name="torso_left" class="body" type="capsule" size="0.0763" fromto="0.0053 0.0239 0.0557 0.0036 0.0390 0.2235"/>
            <geom name="torso_right" class="body" type="capsule" size="0.0763" fromto="0.0053 -0.0239 0.0557 0.0036 -0.0390 0.2235"/>
            <geom name="head" class="body" type="capsule" size="0.0691" fromto="-0.0015 0.0000 0.3225 0.0077 0.0003 0.4090"/>
            <geom name="waist_support" class="body" type="box" size="0.0583156 0.0674156 0.0206557" pos="0.00469914 8.26419e-05 -0.0224623"/>
            <body name="left_shoulder_pitch_link" pos="0.0039563 0.10022 0.23778" quat="0.990264 0.139201 1.38722e-05 -9.86868e-05">
              <inertial pos="0 0.035892 -0.011628" quat="0.654152 0.0130458 -0.326267 0.68225" mass="0.718" diaginertia="0.000465864 0.000432842 0.000406394"/>
              <joint name="left_shoulder_pitch_joint" axis="0 1 0" range="-3.0892 2.6704"/>
              <geom name="left_shoulder_pitch" class="body" type="cylinder" size="0.03 0.025" pos="0 0.04 -0.01" quat="0.707107 0 0.707107 0"/>
              <body name="left_shoulder_roll_link" pos="0 0.038 -0.013831" quat="0.990268 -0.139172 0 0">
                <inertial pos="-0.000227 0.00727 -0.063243" quat="0.701256 -0.0196223 -0.00710317 0.712604" mass="0.643" diaginertia="0.000691311 0.000618011 0.000388977"/>
                <joint name="left_shoulder_roll_joint" axis="1 0 0" range="-1.5882 2.2515"/>
                <geom name="left_shoulder_roll" class="body" type="cylinder" size="0.03 0.015" pos="-0.004 0.006 -0.053" quat="1 0 0 0"/>
                <body name="left_shoulder_yaw_link" pos="0 0.00624 -0.1032">
                  <inertial pos="0.010773 -0.002949 -0.072009" quat="0.716879 -0.0964829 -0.0679942 0.687134" mass="0.734" diaginertia="0.00106187 0.00103217 0.000400661"/>
                  <joint name="left_shoulder_yaw_joint" axis="0 0 1" range="-2.618 2.618"/>
                  <geom name="left_shoulder_yaw" class="body" type="capsule" size="0.0343" fromto="0.0123 -0.0073 -0.0807 0.0018 -0.0003 0.0022"/>
                  <body name="left_elbow_link" pos="0.015783 0 -0.080518">
                    <inertial pos="0.064956 0.004454 -0.010062" quat="0.541765 0.636132 0.388821 0.388129" mass="0.6" diaginertia="0.000443035 0.000421612 0.000259353"/>
                    <joint name="left_elbow_joint" axis="0 1 0" range="-1.0472 2.0944"/>
                    <geom name="left_elbow" class="body" type="capsule" size="0.0311" fromto="0.0763 0.0001 -0.0117 0.0175 0.0143 -0.0040"/>
                    <body name="left_wrist_roll_link" pos="0.1 0.00188791 -0.01">
                      <inertial pos="0.0171394 0.000537591 4.8864e-07" quat="0.575338 0.411667 -0.574906 0.411094" mass="0.085445" diaginertia="5.48211e-05 4.96646e-05 3.57798e-05"/>
                      <joint name="left_wrist_roll_joint" axis="1 0 0" range="-1.97222 1.97222"/>
                      <geom name="left_wrist_roll" class="body" type="capsule" size="0.0226" fromto="0.0219 -0.0002 -0.0002 0.0270 -0.0003 0.0003"/>
                      <body name="left_wrist_pitch_link" pos="0.038 0 0">
                        <inertial pos="0.0229999 -0.00111685 -0.00111658" quat="0.249998 0.661363 0.293036 0.643608" mass="0.48405" diaginertia="0.000430353 0.000429873 0.000164648"/>
                        <joint name="left_wrist_pitch_joint" axis="0 1 0" range="-1.61443 1.61443"/>
                        <geom name="left_wrist_pitch" class="body" type="capsule" size="0.0260" fromto="-0.0019 -0.0008 0.0000 0.0479 0.0000 -0.0008"/>
                        <body name="left_wrist_yaw_link" pos="0.046 0 0">
                          <inertial pos="0.0708244 0.000191745 0.00161742" quat="0.510571 0.526295 0.468078 0.493188" mass="0.254576" diaginertia="0.000646113 0.000559993 0.000147566"/>
                          <joint name="left_wrist_yaw_joint" axis="0 0 1" range="-1.61443 1.61443"/>
                          <geom name="left_wrist_yaw" class="body" type="capsule" size="0.0285" fromto="0.0153 0.0014 -0.0063 0.0148 0.0008 0.0057"/>
                          <geom name="left_hand" class="hand" type="capsule" size="0.0412276" fromto="0.0821418 0.0022723 0.0141021 0.136831 -0.0154133 0.00314732"/>
                        </body>
                      </body>
                    </body>
                  </body>
                </body>
              </body>
            </body>
            <body name="right_shoulder_pitch_link" pos="0.0039563 -0.10021 0.23778" quat="0.990264 -0.139201 1.38722e-05 9.86868e-05">
              <inertial pos="0 -0.035892 -0.011628" quat="0.68225 -0.326267 0.0130458 0.654152" mass="0.718" diaginertia="0.000465864 0.000432842 0.000406394"/>
              <joint name="right_shoulder_pitch_joint" axis="0 1 0" range="-3.0892 2.6704"/>
              <geom name="right_shoulder_pitch" class="body" type="cylinder" size="0.03 0.025" pos="0 -0.04 -0.01" quat="0.707107 0 0.707107 0"/>
              <body name="right_shoulder_roll_link" pos="0 -0.038 -0.013831" quat="0.990268 0.139172 0 0">
                <inertial pos="-0.000227 -0.00727 -0.063243" quat="0.712604 -0.00710317 -0.0196223 0.701256" mass="0.643" diaginertia="0.000691311 0.000618011 0.000388977"/>
                <joint name="right_shoulder_roll_joint" axis="1 0 0" range="-2.2515 1.5882"/>
                <geom name="right_shoulder_roll" class="body" type="cylinder" size="0.03 0.015" pos="-0.004 -0.006 -0.053" quat="1 0 0 0"/>
                <body name="right_shoulder_yaw_link" pos="0 -0.00624 -0.1032">
                  <inertial pos="0.010773 0.002949 -0.072009" quat="0.687134 -0.0679942 -0.0964829 0.716879" mass="0.734" diaginertia="0.00106187 0.00103217 0.000400661"/>
                  <joint name="right_shoulder_yaw_joint" axis="0 0 1" range="-2.618 2.618"/>
                  <geom name="right_shoulder_yaw" class="body" type="capsule" size="0.0342" fromto="0.0125 0.0077 -0.0812 0.0017 0.0009 0.0021"/>
                  <body name="right_elbow_link" pos="0.015783 0 -0.080518">
                    <inertial pos="0.064956 -0.004454 -0.010062" quat="0.388129 0.388821 0.636132 0.541765" mass="0.6" diaginertia="0.000443035 0.000421612 0.000259353"/>
                    <joint name="right_elbow_joint" axis="0 1 0" range="-1.0472 2.0944"/>
                    <geom name="right_elbow" class="body" type="capsule" size="0.0315" fromto="0.0157 -0.0137 -0.0035 0.0754 -0.0007 -0.0117"/>
                    <body name="right_wrist_roll_link" pos="0.1 -0.00188791 -0.01">
                      <inertial pos="0.0171394 -0.000537591 4.8864e-07" quat="0.411667 0.575338 -0.411094 0.574906" mass="0.085445" diaginertia="5.48211e-05 4.96646e-05 3.57798e-05"/>
                      <joint name="right_wrist_roll_joint" axis="1 0 0" range="-1.97222 1.97222"/>
                      <geom name="right_wrist_roll" class="body" type="capsule" size="0.0227" fromto="0.0219 0.0002 0.0002 0.0269 0.0004 0.0005"/>
                      <body name="right_wrist_pitch_link" pos="0.038 0 0">
                        <inertial pos="0.0229999 0.00111685 -0.00111658" quat="0.643608 0.293036 0.661363 0.249998" mass="0.48405" diaginertia="0.000430353 0.000429873 0.000164648"/>
                        <joint name="right_wrist_pitch_joint" axis="0 1 0" range="-1.61443 1.61443"/>
                        <geom name="right_wrist_pitch" class="body" type="capsule" size="0.0260" fromto="-0.0019 0.0009 0.0002 0.0481 0.0002 -0.0009"/>
                        <body name="right_wrist_yaw_link" pos="0.046 0 0">
                          <inertial pos="0.0708244 -0.000191745 0.00161742" quat="0.493188 0.468078 0.526295 0.510571" mass="0.254576" diaginertia="0.000646113 0.000559993 0.000147566"/>
                          <joint name="right_wrist_yaw_joint" axis="0 0 1" range="-1.61443 1.61443"/>
                          <geom name="right_wrist_yaw" class="body" type="capsule" size="0.0287" fromto="0.0154 -0.0005 -0.0056 0.0154 -0.0012 0.0053"/>
                          <geom name="right_hand" class="hand" type="capsule" size="0.04088" fromto="0.137128 0.0155995 0.0033226 0.0827758 -0.00270482 0.0159502"/>
                        </body>
                      </body>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <contact>
    <!-- Pairs whose primitives overlap in ordinary poses while the meshes do not (or barely, < 1 cm) touch. -->
    <exclude body1="pelvis" body2="torso_link"/>  <!-- waist: the meshes never touch over the waist's range -->
    <exclude body1="pelvis" body2="left_hip_roll_link"/>  <!-- hip: the hip-roll motor sits in the pelvis -->
    <exclude body1="left_knee_link" body2="left_ankle_roll_link"/>  <!-- ankle: 17 mm of ankle-pitch link between -->
    <exclude body1="pelvis" body2="right_hip_roll_link"/>  <!-- hip: the hip-roll motor sits in the pelvis -->
    <exclude body1="right_knee_link" body2="right_ankle_roll_link"/>  <!-- ankle: 17 mm of ankle-pitch link between -->
  </contact>

  <keyframe>
    <!-- Standing with every joint at zero: the soles then rest on the floor (0.79186 m below the pelvis origin). -->
    <key name="stand" qpos="0 0 0.79186 1 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0"/>
  </keyframe>

  <actuator>
    <motor name="left_hip_pitch" joint="left_hip_pitch_joint" ctrlrange="-88 88"/>
    <motor name="left_hip_roll" joint="left_hip_roll_joint" ctrlrange="-139 139"/>
    <motor name="left_hip_yaw" joint="left_hip_yaw_joint" ctrlrange="-88 88"/>
    <motor name="left_knee" joint="left_knee_joint" ctrlrange="-139 139"/>
    <motor name="left_ankle_pitch" joint="left_ankle_pitch_joint" ctrlrange="-35 35"/>
    <motor name="left_ankle_roll" joint="left_ankle_roll_joint" ctrlrange="-35 35"/>
    <motor name="right_hip_pitch" joint="right_hip_pitch_joint" ctrlrange="-88 88"/>
    <motor name="right_hip_roll" joint="right_hip_roll_joint" ctrlrange="-139 139"/>
    <motor name="right_hip_yaw" joint="right_hip_yaw_joint" ctrlrange="-88 88"/>
    <motor name="right_knee" joint="right_knee_joint" ctrlrange="-139 139"/>
    <motor name="right_ankle_pitch" joint="right_ankle_pitch_joint" ctrlrange="-35 35"/>
    <motor name="right_ankle_roll" joint="right_ankle_roll_joint" ctrlrange="-35 35"/>
    <motor name="waist_yaw" joint="waist_yaw_joint" ctrlrange="-88 88"/>
    <motor name="waist_roll" joint="waist_roll_joint" ctrlrange="-35 35"/>
    <motor name="waist_pitch" joint="waist_pitch_joint" ctrlrange="-35 35"/>
    <motor name="left_shoulder_pitch" joint="left_shoulder_pitch_joint" ctrlrange="-25 25"/>
    <motor name="left_shoulder_roll" joint="left_shoulder_roll_joint" ctrlrange="-25 25"/>
    <motor name="left_shoulder_yaw" joint="left_shoulder_yaw_joint" ctrlrange="-25 25"/>
    <motor name="left_elbow" joint="left_elbow_joint" ctrlrange="-25 25"/>
    <motor name="left_wrist_roll" joint="left_wrist_roll_joint" ctrlrange="-25 25"/>
    <motor name="left_wrist_pitch" joint="left_wrist_pitch_joint" ctrlrange="-5 5"/>
    <motor name="left_wrist_yaw" joint="left_wrist_yaw_joint" ctrlrange="-5 5"/>
    <motor name="right_shoulder_pitch" joint="right_shoulder_pitch_joint" ctrlrange="-25 25"/>
    <motor name="right_shoulder_roll" joint="right_shoulder_roll_joint" ctrlrange="-25 25"/>
    <motor name="right_shoulder_yaw" joint="right_shoulder_yaw_joint" ctrlrange="-25 25"/>
    <motor name="right_elbow" joint="right_elbow_joint" ctrlrange="-25 25"/>
    <motor name="right_wrist_roll" joint="right_wrist_roll_joint" ctrlrange="-25 25"/>
    <motor name="right_wrist_pitch" joint="right_wrist_pitch_joint" ctrlrange="-5 5"/>
    <motor name="right_wrist_yaw" joint="right_wrist_yaw_joint" ctrlrange="-5 5"/>
  </actuator>
</mujoco>
