<!-- The G1 on a floor, with light and a camera that follows the pelvis: what replay and rendering load. -->
<mujoco model="g1_29dof_scene">
  <include file="g1.xml"/>

  <visual>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>
    <global azimuth="150" elevation="-20" offwidth="1280" offheight="720"/>
    <quality shadowsize="2048"/>
  </visual>

  <asset>
    <texture type="skybox" builtin="gradient" rgb1="0.55 0.7 0.9" rgb2="1 1 1" width="512" height="3072"/>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.62 0.66 0.7" rgb2="0.5 0.54 0.58" width="300"
             height="300" mark="edge" markrgb="0.6 0.6 0.6"/>
    <material name="grid" texture="grid" texrepeat="8 8" texuniform="true" reflectance="0.05"/>
  </asset>

  <worldbody>
    <light pos="0 0 4" dir="0 0 -1" directional="true"/>
    <geom name="floor" type="plane" size="0 0 0.05" material="grid" contype="1" conaffinity="1"/>
    <camera name="track" mode="trackcom" pos="2.6 -2.6 1.4" xyaxes="0.707 0.707 0 -0.26 0.26 0.93"/>
  </worldbody>
</mujoco>
