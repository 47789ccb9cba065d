<!--
  Snapbot, four-legged configuration, for MuJoCo (primitive geoms only).

  Model card (numbers from ../../../../shared/design/architecture.md, section
  "Snapbot, facts from public sources"; see mjcf/README.md for the sources
  and for what is an estimate):
    total mass   1.10 kg = torso 0.24 + battery/controller 0.16 (the
                 remainder of the ~1.1 kg total) + 4 legs x 0.175
    leg          module base 0.063 kg (hip servo, fixed to the torso),
                 link 1 0.037 m / 0.082 kg (carries the knee servo),
                 link 2 0.057 m / 0.015 kg, link 3 0.060 m / 0.015 kg
    hip mounts   (+-0.039, +-0.067) m from the torso centre, i.e. radius
                 0.0775 m at +-60 and +-120 degrees; each leg frame has x
                 pointing radially out, z up
    joints       hip about the leg frame's y axis (lifts the leg, +-0.7505
                 rad), knee about its x axis (swings the hanging lower leg
                 tangentially, +-0.6981 rad); names, order and limits are
                 those of config/joints.yaml (a test checks they agree)
    servos       XL-320 at 7.4 V: 0.39 N m stall torque (forcerange), 114 rpm
                 = 11.94 rad/s no load; joint damping 0.39/11.94 = 0.033 N m s
                 makes the motor's torque-speed line; armature is the
                 reflected rotor inertia (estimate, see README)
  Sign conventions: positive hip presses the foot down (raises the body);
  positive knee moves the foot counter-clockwise around the torso as seen
  from above.

  Visual-only geoms (group 2, no contacts, no mass): the yellow (front) and
  blue (back) marker discs on top of the torso, for the ceiling camera.
  The scene (floor, lights, camera) lives in snapbot_sim and includes this file.
-->
<mujoco model="snapbot">
  <compiler angle="radian" autolimits="true"/>

  <default>
    <default class="snapbot">
      <geom contype="1" conaffinity="0" condim="3" friction="0.8 0.02 0.001" material="plastic"/>
      <joint damping="0.033" armature="0.002" frictionloss="0.002"/>
      <!-- Servo: proportional position control, torque clipped at stall. -->
      <position kp="10" forcerange="-0.39 0.39"/>
      <default class="hip">
        <joint axis="0 1 0" range="-0.7505 0.7505"/>
        <position ctrlrange="-0.7505 0.7505"/>
      </default>
      <default class="knee">
        <joint axis="1 0 0" range="-0.6981 0.6981"/>
        <position ctrlrange="-0.6981 0.6981"/>
      </default>
      <default class="servo">
        <geom type="box" material="servo"/>
      </default>
      <default class="link">
        <geom type="capsule" size="0.006"/>
      </default>
      <default class="foot">
        <geom type="sphere" size="0.008" mass="0" friction="0.9 0.02 0.001" material="rubber"/>
      </default>
      <default class="marker">
        <geom type="cylinder" size="0.025 0.001" contype="0" conaffinity="0" group="2" density="0"/>
      </default>
    </default>
  </default>

  <asset>
    <material name="plastic" rgba="0.82 0.82 0.80 1" specular="0" shininess="0"/>
    <material name="servo" rgba="0.15 0.15 0.16 1" specular="0" shininess="0"/>
    <material name="rubber" rgba="0.25 0.25 0.25 1" specular="0" shininess="0"/>
    <material name="marker_yellow" rgba="1 0.85 0 1" specular="0" shininess="0"/>
    <material name="marker_blue" rgba="0 0.25 1 1" specular="0" shininess="0"/>
  </asset>

  <worldbody>
    <body name="torso" pos="0 0 0.117" childclass="snapbot">
      <freejoint name="root"/>
      <!-- Hexagonal plate of the real robot as a cylinder reaching the mounts. -->
      <geom name="torso" type="cylinder" size="0.075 0.018" mass="0.24"/>
      <!-- Battery and controller board inside the plate: the rest of the total mass. -->
      <geom name="battery" type="box" size="0.03 0.045 0.012" mass="0.16" contype="0" material="servo"/>
      <geom name="marker_yellow" class="marker" pos="0.035 0 0.0195" material="marker_yellow"/>
      <geom name="marker_blue" class="marker" pos="-0.035 0 0.0195" material="marker_blue"/>

      <body name="fl_base" pos="0.039 0.067 0" euler="0 0 1.0472">
        <geom name="fl_base" class="servo" size="0.016 0.012 0.018" pos="0.016 0 0" mass="0.063"/>
        <body name="fl_link1" pos="0.032 0 0">
          <joint name="fl_hip" class="hip"/>
          <geom name="fl_link1" class="servo" size="0.0185 0.012 0.016" pos="0.0185 0 0" mass="0.082"/>
          <body name="fl_link2" pos="0.037 0 0">
            <joint name="fl_knee" class="knee"/>
            <geom name="fl_link2" class="link" fromto="0 0 0 0.0285 0 -0.049" mass="0.015"/>
            <geom name="fl_link3" class="link" fromto="0.0285 0 -0.049 0.0285 0 -0.109" mass="0.015"/>
            <geom name="fl_foot" class="foot" pos="0.0285 0 -0.109"/>
          </body>
        </body>
      </body>

      <body name="fr_base" pos="0.039 -0.067 0" euler="0 0 -1.0472">
        <geom name="fr_base" class="servo" size="0.016 0.012 0.018" pos="0.016 0 0" mass="0.063"/>
        <body name="fr_link1" pos="0.032 0 0">
          <joint name="fr_hip" class="hip"/>
          <geom name="fr_link1" class="servo" size="0.0185 0.012 0.016" pos="0.0185 0 0" mass="0.082"/>
          <body name="fr_link2" pos="0.037 0 0">
            <joint name="fr_knee" class="knee"/>
            <geom name="fr_link2" class="link" fromto="0 0 0 0.0285 0 -0.049" mass="0.015"/>
            <geom name="fr_link3" class="link" fromto="0.0285 0 -0.049 0.0285 0 -0.109" mass="0.015"/>
            <geom name="fr_foot" class="foot" pos="0.0285 0 -0.109"/>
          </body>
        </body>
      </body>

      <body name="rl_base" pos="-0.039 0.067 0" euler="0 0 2.0944">
        <geom name="rl_base" class="servo" size="0.016 0.012 0.018" pos="0.016 0 0" mass="0.063"/>
        <body name="rl_link1" pos="0.032 0 0">
          <joint name="rl_hip" class="hip"/>
          <geom name="rl_link1" class="servo" size="0.0185 0.012 0.016" pos="0.0185 0 0" mass="0.082"/>
          <body name="rl_link2" pos="0.037 0 0">
            <joint name="rl_knee" class="knee"/>
            <geom name="rl_link2" class="link" fromto="0 0 0 0.0285 0 -0.049" mass="0.015"/>
            <geom name="rl_link3" class="link" fromto="0.0285 0 -0.049 0.0285 0 -0.109" mass="0.015"/>
            <geom name="rl_foot" class="foot" pos="0.0285 0 -0.109"/>
          </body>
        </body>
      </body>

      <body name="rr_base" pos="-0.039 -0.067 0" euler="0 0 -2.0944">
        <geom name="rr_base" class="servo" size="0.016 0.012 0.018" pos="0.016 0 0" mass="0.063"/>
        <body name="rr_link1" pos="0.032 0 0">
          <joint name="rr_hip" class="hip"/>
          <geom name="rr_link1" class="servo" size="0.0185 0.012 0.016" pos="0.0185 0 0" mass="0.082"/>
          <body name="rr_link2" pos="0.037 0 0">
            <joint name="rr_knee" class="knee"/>
            <geom name="rr_link2" class="link" fromto="0 0 0 0.0285 0 -0.049" mass="0.015"/>
            <geom name="rr_link3" class="link" fromto="0.0285 0 -0.049 0.0285 0 -0.109" mass="0.015"/>
            <geom name="rr_foot" class="foot" pos="0.0285 0 -0.109"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <!-- One servo per joint, in the joint table's order. -->
  <actuator>
    <position name="fl_hip" joint="fl_hip" class="hip"/>
    <position name="fl_knee" joint="fl_knee" class="knee"/>
    <position name="fr_hip" joint="fr_hip" class="hip"/>
    <position name="fr_knee" joint="fr_knee" class="knee"/>
    <position name="rl_hip" joint="rl_hip" class="hip"/>
    <position name="rl_knee" joint="rl_knee" class="knee"/>
    <position name="rr_hip" joint="rr_hip" class="hip"/>
    <position name="rr_knee" joint="rr_knee" class="knee"/>
  </actuator>
</mujoco>
