<mujoco model="frame4-fb scene">
  <compiler angle="radian"/>

  <visual>
    <headlight ambient="0.3 0.3 0.3" diffuse="0.6 0.6 0.6"/>
  </visual>

  <asset>
    <texture type="2d" colorspace="auto" name="grid" builtin="checker" rgb1="0.2 0.3 0.4" rgb2="0.1 0.2 0.3" width="300" height="300"/>
    <material name="grid" texture="grid" texrepeat="5 5" reflectance="0.2"/>
  </asset>

  <include file="frame4-fb.xml"/>

  <worldbody>
    <geom name="floor" size="0 0 0.05" pos="0 0 -0.25" type="plane" contype="0" conaffinity="0" material="grid"/>
    <light pos="0 0 3"/>
  </worldbody>
</mujoco>
