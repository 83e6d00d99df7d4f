<!--
  limmt's description of the 29-DoF Unitree G1 (nq 36, nv 35, nu 29).

  Kinematics and inertia (body offsets, joint axes and ranges, masses, inertias) follow Unitree's published model,
  unitreerobotics/unitree_mujoco unitree_robots/g1/g1_29dof.xml (BSD-3-Clause), with its body and joint names and
  order. Collision geometry is primitives fitted to Unitree's link meshes (capsules along each link, boxes for the
  pelvis and torso), so nothing here needs mesh files. The feet keep Unitree's four contact spheres (r = 5 mm), so the
  sole sits 0.035 m below the ankle-roll origin as on the real robot.

  Collision bits: the floor (scene.xml) and the sole spheres are contype 1; links are contype 2 and collide with the
  floor and each other; the foot plates (contype 4) collide with links and each other but not the floor, so floor
  contact and penetration come from the sole spheres alone. Parent-child pairs are filtered by MuJoCo; the pairs
  listed under <contact> touch by construction.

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
        <geom name="left_hip_pitch" class="body" type="capsule" size="0.0488115" fromto="-0.0144519 0.0275096 -0.0193361 -0.00412647 0.0544999 -0.0386936"/>
        <body name="left_hip_roll_link" pos="0 0.052 -0.030465" quat="0.996179 0 -0.0873386 0">
          <inertial pos="0.029812 -0.001045 -0.087934" quat="0.977808 -1.97119e-05 0.205576 -0.0403793" mass="1.52" diaginertia="0.00254986 0.00241169 0.00148755"/>
          <joint name="left_hip_roll_joint" axis="1 0 0" range="-0.5236 2.9671"/>
          <geom name="left_hip_roll" class="body" type="capsule" size="0.0488126" fromto="0.0237226 0.000229328 -0.0889398 0.0497999 -0.00159801 -0.00985595"/>
          <body name="left_hip_yaw_link" pos="0.025001 0 -0.12412">
            <inertial pos="-0.057709 -0.010981 -0.15078" quat="0.600598 0.15832 0.223482 0.751181" mass="1.702" diaginertia="0.00776166 0.00717575 0.00160139"/>
            <joint name="left_hip_yaw_joint" axis="0 0 1" range="-2.7576 2.7576"/>
            <geom name="left_hip_yaw" class="body" type="capsule" size="0.0494849" fromto="-0.00197237 -0.000740616 -0.0313354 -0.0651527 -0.00331625 -0.18244"/>
            <body name="left_knee_link" pos="-0.078273 0.0021489 -0.17734" quat="0.996179 0 0.0873386 0">
              <inertial pos="0.005457 0.003964 -0.12074" quat="0.923418 -0.0327699 0.0158246 0.382067" mass="1.932" diaginertia="0.0113804 0.0112778 0.00146458"/>
              <joint name="left_knee_joint" axis="0 1 0" range="-0.087267 2.8798"/>
              <geom name="left_knee" class="body" type="capsule" size="0.0454829" fromto="0.00845918 0.0103917 -0.00482202 0.00618905 -0.0037325 -0.27006"/>
              <body name="left_ankle_pitch_link" pos="0 -9.4445e-05 -0.30001">
                <inertial pos="-0.007269 0 0.011137" quat="0.603053 0.369225 0.369225 0.603053" mass="0.074" diaginertia="1.89e-05 1.40805e-05 6.9195e-06"/>
                <joint name="left_ankle_pitch_joint" axis="0 1 0" range="-0.87267 0.5236"/>
                <geom name="left_ankle_pitch" class="body" type="capsule" size="0.00985204" fromto="-0.0165667 9.5645e-06 -0.0175551 0.00278268 0.00042621 0.00180528"/>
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
        <geom name="right_hip_pitch" class="body" type="capsule" size="0.0488372" fromto="-0.00417211 -0.0544533 -0.0387733 -0.0144548 -0.0274711 -0.0196046"/>
        <body name="right_hip_roll_link" pos="0 -0.052 -0.030465" quat="0.996179 0 -0.0873386 0">
          <inertial pos="0.029812 0.001045 -0.087934" quat="0.977808 1.97119e-05 0.205576 0.0403793" mass="1.52" diaginertia="0.00254986 0.00241169 0.00148755"/>
          <joint name="right_hip_roll_joint" axis="1 0 0" range="-2.9671 0.5236"/>
          <geom name="right_hip_roll" class="body" type="capsule" size="0.0487438" fromto="0.0236564 -9.07579e-05 -0.0890019 0.0498663 0.00136427 -0.00982924"/>
          <body name="right_hip_yaw_link" pos="0.025001 0 -0.12412">
            <inertial pos="-0.057709 0.010981 -0.15078" quat="0.751181 0.223482 0.15832 0.600598" mass="1.702" diaginertia="0.00776166 0.00717575 0.00160139"/>
            <joint name="right_hip_yaw_joint" axis="0 0 1" range="-2.7576 2.7576"/>
            <geom name="right_hip_yaw" class="body" type="capsule" size="0.0493995" fromto="-0.00203195 0.00103732 -0.0312467 -0.0651661 0.00343704 -0.182499"/>
            <body name="right_knee_link" pos="-0.078273 -0.0021489 -0.17734" quat="0.996179 0 0.0873386 0">
              <inertial pos="0.005457 -0.003964 -0.12074" quat="0.923439 0.0345276 0.0116333 -0.382012" mass="1.932" diaginertia="0.011374 0.0112843 0.00146452"/>
              <joint name="right_knee_joint" axis="0 1 0" range="-0.087267 2.8798"/>
              <geom name="right_knee" class="body" type="capsule" size="0.0456131" fromto="0.00862196 -0.0102529 -0.00495803 0.00610358 0.00375052 -0.269907"/>
              <body name="right_ankle_pitch_link" pos="0 9.4445e-05 -0.30001">
                <inertial pos="-0.007269 0 0.011137" quat="0.603053 0.369225 0.369225 0.603053" mass="0.074" diaginertia="1.89e-05 1.40805e-05 6.9195e-06"/>
                <joint name="right_ankle_pitch_joint" axis="0 1 0" range="-0.87267 0.5236"/>
                <geom name="right_ankle_pitch" class="body" type="capsule" size="0.00985203" fromto="-0.0165668 -9.57899e-06 -0.0175551 0.0027827 -0.000426202 0.00180527"/>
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
            <geom name="torso" class="body" type="box" size="0.0751349 0.098 0.155151" pos="0.00849201 0 0.145212"/>
            <geom name="head" class="body" type="capsule" size="0.0671836" fromto="0.00873552 -0.000520447 0.323672 0.0300691 0.000430228 0.403599"/>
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
                  <geom name="left_shoulder_yaw" class="body" type="capsule" size="0.0358899" fromto="0.0111406 -0.0213897 -0.0780544 0.00110572 0.00439396 0.00361003"/>
                  <body name="left_elbow_link" pos="0.015783 0 -0.080518">
                    <inertial pos="0.064956 0.004454 -0.010062" quat="0.541765 0.636132 0.388821 0.388129" mass="0.6" diaginertia="0.000443035 0.000421612 0.000259353"/>
                    <joint name="left_elbow_joint" axis="0 1 0" range="-1.0472 2.0944"/>
                    <geom name="left_elbow" class="body" type="capsule" size="0.0337667" fromto="0.0057403 0.0258397 -0.00106848 0.0733857 0.00285442 -0.012504"/>
                    <body name="left_wrist_roll_link" pos="0.1 0.00188791 -0.01">
                      <inertial pos="0.0171394 0.000537591 4.8864e-07" quat="0.575338 0.411667 -0.574906 0.411094" mass="0.085445" diaginertia="5.48211e-05 4.96646e-05 3.57798e-05"/>
                      <joint name="left_wrist_roll_joint" axis="1 0 0" range="-1.97222 1.97222"/>
                      <geom name="left_wrist_roll" class="body" type="capsule" size="0.0322191" fromto="0.017871 0.00141539 -5.77304e-05 0.019501 -0.00384203 -1.1959e-05"/>
                      <body name="left_wrist_pitch_link" pos="0.038 0 0">
                        <inertial pos="0.0229999 -0.00111685 -0.00111658" quat="0.249998 0.661363 0.293036 0.643608" mass="0.48405" diaginertia="0.000430353 0.000429873 0.000164648"/>
                        <joint name="left_wrist_pitch_joint" axis="0 1 0" range="-1.61443 1.61443"/>
                        <geom name="left_wrist_pitch" class="body" type="capsule" size="0.0320974" fromto="0.00328343 -0.000325002 -0.0017569 0.0427935 -0.00118022 -0.000788173"/>
                        <body name="left_wrist_yaw_link" pos="0.046 0 0">
                          <inertial pos="0.0708244 0.000191745 0.00161742" quat="0.510571 0.526295 0.468078 0.493188" mass="0.254576" diaginertia="0.000646113 0.000559993 0.000147566"/>
                          <joint name="left_wrist_yaw_joint" axis="0 0 1" range="-1.61443 1.61443"/>
                          <geom name="left_wrist_yaw" class="body" type="capsule" size="0.0296921" fromto="0.0215981 0.00114503 0.00256245 0.022079 0.00120897 -0.00203556"/>
                          <geom name="left_hand" class="body" type="capsule" size="0.0412276" fromto="0.0821418 0.0022723 0.0141021 0.136831 -0.0154133 0.00314732"/>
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
                  <geom name="right_shoulder_yaw" class="body" type="capsule" size="0.0358824" fromto="0.00114605 -0.00449984 0.00361898 0.0112122 0.021422 -0.0780351"/>
                  <body name="right_elbow_link" pos="0.015783 0 -0.080518">
                    <inertial pos="0.064956 -0.004454 -0.010062" quat="0.388129 0.388821 0.636132 0.541765" mass="0.6" diaginertia="0.000443035 0.000421612 0.000259353"/>
                    <joint name="right_elbow_joint" axis="0 1 0" range="-1.0472 2.0944"/>
                    <geom name="right_elbow" class="body" type="capsule" size="0.0336518" fromto="0.00567713 -0.0261649 -0.000890737 0.0736249 -0.00357399 -0.0125633"/>
                    <body name="right_wrist_roll_link" pos="0.1 -0.00188791 -0.01">
                      <inertial pos="0.0171394 -0.000537591 4.8864e-07" quat="0.411667 0.575338 -0.411094 0.574906" mass="0.085445" diaginertia="5.48211e-05 4.96646e-05 3.57798e-05"/>
                      <joint name="right_wrist_roll_joint" axis="1 0 0" range="-1.97222 1.97222"/>
                      <geom name="right_wrist_roll" class="body" type="capsule" size="0.0319399" fromto="0.0178821 -0.00144195 5.60017e-05 0.0192655 0.00358369 4.00872e-05"/>
                      <body name="right_wrist_pitch_link" pos="0.038 0 0">
                        <inertial pos="0.0229999 0.00111685 -0.00111658" quat="0.643608 0.293036 0.661363 0.249998" mass="0.48405" diaginertia="0.000430353 0.000429873 0.000164648"/>
                        <joint name="right_wrist_pitch_joint" axis="0 1 0" range="-1.61443 1.61443"/>
                        <geom name="right_wrist_pitch" class="body" type="capsule" size="0.0323487" fromto="0.042256 0.000725701 -0.0011773 0.00346145 0.00161383 -0.000977435"/>
                        <body name="right_wrist_yaw_link" pos="0.046 0 0">
                          <inertial pos="0.0708244 -0.000191745 0.00161742" quat="0.493188 0.468078 0.526295 0.510571" mass="0.254576" diaginertia="0.000646113 0.000559993 0.000147566"/>
                          <joint name="right_wrist_yaw_joint" axis="0 0 1" range="-1.61443 1.61443"/>
                          <geom name="right_wrist_yaw" class="body" type="capsule" size="0.0293102" fromto="0.0225123 -0.00129367 -0.00348884 0.0202084 -0.000812173 0.00576903"/>
                          <geom name="right_hand" class="body" type="capsule" size="0.04088" fromto="0.137128 0.0155995 0.0033226 0.0827758 -0.00270482 0.0159502"/>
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
    <exclude body1="pelvis" body2="torso_link"/>  <!-- waist cluster: the primitives meet at full waist pitch -->
    <exclude body1="pelvis" body2="left_hip_roll_link"/>  <!-- hip cluster: the hip-roll motor sits in the pelvis -->
    <exclude body1="left_knee_link" body2="left_ankle_roll_link"/>  <!-- ankle cluster: 17 mm of ankle-pitch link between -->
    <exclude body1="torso_link" body2="left_shoulder_roll_link"/>  <!-- shoulder cluster -->
    <exclude body1="torso_link" body2="left_shoulder_yaw_link"/>  <!-- shoulder cluster: the upper arm starts at the chest -->
    <exclude body1="left_shoulder_pitch_link" body2="left_shoulder_yaw_link"/>  <!-- shoulder cluster -->
    <exclude body1="left_elbow_link" body2="left_wrist_pitch_link"/>  <!-- wrist cluster: the forearm runs into the wrist -->
    <exclude body1="left_wrist_roll_link" body2="left_wrist_yaw_link"/>  <!-- wrist cluster -->
    <exclude body1="pelvis" body2="right_hip_roll_link"/>  <!-- hip cluster: the hip-roll motor sits in the pelvis -->
    <exclude body1="right_knee_link" body2="right_ankle_roll_link"/>  <!-- ankle cluster: 17 mm of ankle-pitch link between -->
    <exclude body1="torso_link" body2="right_shoulder_roll_link"/>  <!-- shoulder cluster -->
    <exclude body1="torso_link" body2="right_shoulder_yaw_link"/>  <!-- shoulder cluster: the upper arm starts at the chest -->
    <exclude body1="right_shoulder_pitch_link" body2="right_shoulder_yaw_link"/>  <!-- shoulder cluster -->
    <exclude body1="right_elbow_link" body2="right_wrist_pitch_link"/>  <!-- wrist cluster: the forearm runs into the wrist -->
    <exclude body1="right_wrist_roll_link" body2="right_wrist_yaw_link"/>  <!-- wrist cluster -->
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
