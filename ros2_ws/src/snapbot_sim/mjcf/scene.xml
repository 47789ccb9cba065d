<!--
  The world around Snapbot: floor, lights and the ceiling camera.
  The robot comes from snapbot_description/mjcf/snapbot.xml (included by
  name; snapbot_sim.simulator resolves the path). Camera height, field of
  view and image size are overridden from the simulator's parameters.

  Lighting is kept flat on purpose: weak headlight, no specular highlights,
  one diffuse light from straight above, no shadows, so the yellow and blue
  markers stay saturated for the colour-marker localizer.
-->
<mujoco model="snapbot_scene">
  <include file="snapbot.xml"/>

  <option timestep="0.002" integrator="implicitfast" cone="elliptic" impratio="1"/>

  <visual>
    <global offwidth="640" offheight="480"/>
    <headlight ambient="0.35 0.35 0.35" diffuse="0.25 0.25 0.25" specular="0 0 0"/>
    <quality shadowsize="0"/>
    <map znear="0.01" zfar="50"/>
  </visual>

  <asset>
    <texture name="floor" type="2d" builtin="checker" width="512" height="512"
             rgb1="0.62 0.62 0.60" rgb2="0.55 0.55 0.53"/>
    <material name="floor" texture="floor" texrepeat="10 10" texuniform="true" specular="0" shininess="0"/>
  </asset>

  <worldbody>
    <light name="ceiling" pos="0 0 3" dir="0 0 -1" directional="true" castshadow="false"
           diffuse="0.45 0.45 0.45" specular="0 0 0"/>
    <!-- contype 0 / conaffinity 1: the robot's geoms (contype 1) touch the
         floor but not each other. -->
    <geom name="floor" type="plane" size="5 5 0.05" material="floor" contype="0" conaffinity="1"
          friction="0.8 0.02 0.001"/>
    <!-- Ceiling camera: default frame looks along -z with image right = world
         +x and image up = world +y. -->
    <camera name="ceiling" pos="0 0 1.2" fovy="55"/>
  </worldbody>
</mujoco>
