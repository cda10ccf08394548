<!--
  Biped after the 2012 Bauman MSTU laboratory robot (Kovalchuk et al.): electro-hydraulic
  position-servo drives, a force-torque sensor in each foot, compliant feet (four rubber cubes
  under each sole), a strapdown IMU in the torso.

  Geometry (metres, radians): hips 0.18 m apart (y = +-0.09), hip centre 0.08 below the torso
  origin; thigh 0.32, shank 0.32; ankle axes 0.09 above the ground: ankle -> 0.03 -> FTS centre
  -> 0.06 -> contact plane (sole plate 0.015, cubes 0.03). Sole 0.22 x 0.12, cubes 0.03 at the
  corners. Hip axes (yaw z, roll x, pitch y) intersect at the hip centre, ankle axes (pitch y,
  roll x) at the ankle centre: closed-form IK (envs/kinematics.py).

  Masses, servo gains, armature, damping, friction, contact softness, timestep and integrator
  written here are the nominal values; envs/robot.py:build_spec overwrites them from
  configs/robot.yaml (RobotConfig), which is the one place to change them.

  Collision bits: ground geoms contype=1 conaffinity=1 (terrain must do the same);
  cubes contype=2 conaffinity=1 (touch the ground only, and they have priority=1 so their
  friction/solref/solimp define the contact); links contype=4 conaffinity=1 (touch the
  ground for fall detection, never each other); visual geoms collide with nothing.
-->
<mujoco model="bmstu_biped">
  <compiler angle="radian" autolimits="true" inertiafromgeom="false"/>
  <option timestep="0.001" integrator="implicitfast" cone="pyramidal"/>
  <size memory="4M"/>

  <visual>
    <global offwidth="960" offheight="720"/>
  </visual>

  <default>
    <joint damping="1.0" armature="0.08" limited="true"/>
    <geom contype="0" conaffinity="0" rgba="0.6 0.6 0.65 1"/>
    <position kp="3000" kv="50" forcelimited="true" ctrllimited="true" inheritrange="1"/>
    <default class="hip_yaw">
      <joint range="-0.6 0.6" armature="0.05"/>
    </default>
    <default class="hip_roll">
      <joint range="-0.5 0.5"/>
    </default>
    <default class="hip_pitch">
      <joint range="-1.8 0.7"/>
    </default>
    <default class="knee">
      <joint range="0.0 2.3"/>
    </default>
    <default class="ankle_pitch">
      <joint range="-1.0 0.8" armature="0.05"/>
    </default>
    <default class="ankle_roll">
      <joint range="-0.5 0.5" armature="0.05"/>
    </default>
    <default class="visual">
      <geom contype="0" conaffinity="0" group="1"/>
    </default>
    <default class="link">
      <geom contype="4" conaffinity="1" group="1"/>
    </default>
    <default class="sole">
      <geom contype="4" conaffinity="1" group="1" rgba="0.3 0.3 0.35 1"/>
    </default>
    <default class="cube">
      <geom type="box" size="0.015 0.015 0.015" contype="2" conaffinity="1" condim="3"
            priority="1" friction="0.9 0.005 0.0001" solref="0.015 1" solimp="0.6 0.7 0.002 0.5 2"
            group="0" rgba="0.1 0.1 0.1 1"/>
    </default>
  </default>

  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.2 0.3 0.4" rgb2="0.3 0.4 0.5"
             width="512" height="512"/>
    <material name="grid" texture="grid" texrepeat="8 8" reflectance="0.1"/>
  </asset>

  <worldbody>
    <light name="sun" pos="0 0 4" dir="0 0 -1" directional="true"/>
    <geom name="floor" type="plane" size="0 0 0.05" material="grid" contype="1" conaffinity="1"
          friction="0.9 0.005 0.0001"/>
    <body name="torso" pos="0 0 0.77">
      <freejoint name="root"/>
      <camera name="track" mode="trackcom" pos="0.4 -2.6 0.2" xyaxes="1 0 0 0 0.1 1"/>
      <!-- torso + pelvis as one rigid body: 24 kg, CoM 0.12 above the torso origin -->
      <inertial pos="0 0 0.12" mass="24" diaginertia="0.62 0.52 0.24"/>
      <geom name="pelvis" class="link" type="box" size="0.07 0.13 0.05" pos="0 0 -0.03"/>
      <geom name="chest" class="link" type="box" size="0.09 0.15 0.19" pos="0 0 0.21"
            rgba="0.7 0.45 0.3 1"/>
      <site name="imu" pos="0 0 0.15" size="0.01" rgba="0 0 1 1"/>
      <body name="left_hip_yaw_link" pos="0 0.09 -0.08">
        <joint name="left_hip_yaw" class="hip_yaw" axis="0 0 1"/>
        <inertial pos="0 0 0.03" mass="0.8" diaginertia="0.0015 0.0015 0.0012"/>
        <geom class="visual" type="cylinder" size="0.035 0.02" pos="0 0 0.045"/>
        <body name="left_hip_roll_link">
          <joint name="left_hip_roll" class="hip_roll" axis="1 0 0"/>
          <inertial pos="0 0 0" mass="1.0" diaginertia="0.0018 0.0018 0.0015"/>
          <geom class="visual" type="cylinder" size="0.04 0.04" quat="0.7071068 0.7071068 0 0"/>
          <body name="left_thigh">
            <joint name="left_hip_pitch" class="hip_pitch" axis="0 1 0"/>
            <inertial pos="0 0 -0.14" mass="2.9" diaginertia="0.030 0.030 0.004"/>
            <geom class="link" type="capsule" fromto="0 0 -0.06 0 0 -0.27" size="0.045"/>
            <body name="left_shank" pos="0 0 -0.32">
              <joint name="left_knee" class="knee" axis="0 1 0"/>
              <inertial pos="0 0 -0.13" mass="1.8" diaginertia="0.018 0.018 0.0025"/>
              <geom class="link" type="capsule" fromto="0 0 -0.05 0 0 -0.27" size="0.04"/>
              <body name="left_ankle_pitch_link" pos="0 0 -0.32">
                <joint name="left_ankle_pitch" class="ankle_pitch" axis="0 1 0"/>
                <inertial pos="0 0 0" mass="0.4" diaginertia="0.0004 0.0004 0.0004"/>
                <geom class="visual" type="cylinder" size="0.03 0.035" quat="0.7071068 0.7071068 0 0"/>
                <body name="left_ankle_roll_link">
                  <joint name="left_ankle_roll" class="ankle_roll" axis="1 0 0"/>
                  <inertial pos="0 0 -0.01" mass="0.3" diaginertia="0.0003 0.0003 0.0003"/>
                  <geom class="visual" type="cylinder" size="0.03 0.035" quat="0.7071068 0 0.7071068 0"/>
                  <!-- force-torque sensor housing, welded under the ankle roll link (SPEC F3) -->
                  <body name="left_fts" pos="0 0 -0.03">
                    <inertial pos="0 0 0" mass="0.3" diaginertia="0.0002 0.0002 0.0003"/>
                    <geom class="link" type="cylinder" size="0.045 0.012"/>
                    <!-- sole plate, welded under the sensor; its origin is the sensor centre -->
                    <body name="left_sole">
                      <inertial pos="0 0 -0.03" mass="0.5" diaginertia="0.0007 0.0022 0.0028"/>
                      <site name="left_fts" pos="0 0 0" size="0.01" rgba="1 0.5 0 1"/>
                      <site name="left_sole_centre" pos="0 0 -0.06" size="0.008" rgba="0 1 0 1"/>
                      <geom name="left_sole_plate" class="sole" type="box" size="0.11 0.06 0.0075" pos="0 0 -0.0225"/>
                      <geom name="left_cube_0" class="cube" pos="0.095 0.045 -0.045"/>
                      <geom name="left_cube_1" class="cube" pos="0.095 -0.045 -0.045"/>
                      <geom name="left_cube_2" class="cube" pos="-0.095 0.045 -0.045"/>
                      <geom name="left_cube_3" class="cube" pos="-0.095 -0.045 -0.045"/>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
      <body name="right_hip_yaw_link" pos="0 -0.09 -0.08">
        <joint name="right_hip_yaw" class="hip_yaw" axis="0 0 1"/>
        <inertial pos="0 0 0.03" mass="0.8" diaginertia="0.0015 0.0015 0.0012"/>
        <geom class="visual" type="cylinder" size="0.035 0.02" pos="0 0 0.045"/>
        <body name="right_hip_roll_link">
          <joint name="right_hip_roll" class="hip_roll" axis="1 0 0"/>
          <inertial pos="0 0 0" mass="1.0" diaginertia="0.0018 0.0018 0.0015"/>
          <geom class="visual" type="cylinder" size="0.04 0.04" quat="0.7071068 0.7071068 0 0"/>
          <body name="right_thigh">
            <joint name="right_hip_pitch" class="hip_pitch" axis="0 1 0"/>
            <inertial pos="0 0 -0.14" mass="2.9" diaginertia="0.030 0.030 0.004"/>
            <geom class="link" type="capsule" fromto="0 0 -0.06 0 0 -0.27" size="0.045"/>
            <body name="right_shank" pos="0 0 -0.32">
              <joint name="right_knee" class="knee" axis="0 1 0"/>
              <inertial pos="0 0 -0.13" mass="1.8" diaginertia="0.018 0.018 0.0025"/>
              <geom class="link" type="capsule" fromto="0 0 -0.05 0 0 -0.27" size="0.04"/>
              <body name="right_ankle_pitch_link" pos="0 0 -0.32">
                <joint name="right_ankle_pitch" class="ankle_pitch" axis="0 1 0"/>
                <inertial pos="0 0 0" mass="0.4" diaginertia="0.0004 0.0004 0.0004"/>
                <geom class="visual" type="cylinder" size="0.03 0.035" quat="0.7071068 0.7071068 0 0"/>
                <body name="right_ankle_roll_link">
                  <joint name="right_ankle_roll" class="ankle_roll" axis="1 0 0"/>
                  <inertial pos="0 0 -0.01" mass="0.3" diaginertia="0.0003 0.0003 0.0003"/>
                  <geom class="visual" type="cylinder" size="0.03 0.035" quat="0.7071068 0 0.7071068 0"/>
                  <!-- force-torque sensor housing, welded under the ankle roll link (SPEC F3) -->
                  <body name="right_fts" pos="0 0 -0.03">
                    <inertial pos="0 0 0" mass="0.3" diaginertia="0.0002 0.0002 0.0003"/>
                    <geom class="link" type="cylinder" size="0.045 0.012"/>
                    <!-- sole plate, welded under the sensor; its origin is the sensor centre -->
                    <body name="right_sole">
                      <inertial pos="0 0 -0.03" mass="0.5" diaginertia="0.0007 0.0022 0.0028"/>
                      <site name="right_fts" pos="0 0 0" size="0.01" rgba="1 0.5 0 1"/>
                      <site name="right_sole_centre" pos="0 0 -0.06" size="0.008" rgba="0 1 0 1"/>
                      <geom name="right_sole_plate" class="sole" type="box" size="0.11 0.06 0.0075" pos="0 0 -0.0225"/>
                      <geom name="right_cube_0" class="cube" pos="0.095 0.045 -0.045"/>
                      <geom name="right_cube_1" class="cube" pos="0.095 -0.045 -0.045"/>
                      <geom name="right_cube_2" class="cube" pos="-0.095 0.045 -0.045"/>
                      <geom name="right_cube_3" class="cube" pos="-0.095 -0.045 -0.045"/>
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

  <actuator>
    <position name="left_hip_yaw" joint="left_hip_yaw" kp="1500" kv="30" forcerange="-100 100"/>
    <position name="left_hip_roll" joint="left_hip_roll" kp="3000" kv="50" forcerange="-250 250"/>
    <position name="left_hip_pitch" joint="left_hip_pitch" kp="3000" kv="50" forcerange="-250 250"/>
    <position name="left_knee" joint="left_knee" kp="3000" kv="50" forcerange="-250 250"/>
    <position name="left_ankle_pitch" joint="left_ankle_pitch" kp="2500" kv="25" forcerange="-150 150"/>
    <position name="left_ankle_roll" joint="left_ankle_roll" kp="2500" kv="25" forcerange="-150 150"/>
    <position name="right_hip_yaw" joint="right_hip_yaw" kp="1500" kv="30" forcerange="-100 100"/>
    <position name="right_hip_roll" joint="right_hip_roll" kp="3000" kv="50" forcerange="-250 250"/>
    <position name="right_hip_pitch" joint="right_hip_pitch" kp="3000" kv="50" forcerange="-250 250"/>
    <position name="right_knee" joint="right_knee" kp="3000" kv="50" forcerange="-250 250"/>
    <position name="right_ankle_pitch" joint="right_ankle_pitch" kp="2500" kv="25" forcerange="-150 150"/>
    <position name="right_ankle_roll" joint="right_ankle_roll" kp="2500" kv="25" forcerange="-150 150"/>
  </actuator>

  <sensor>
    <gyro name="imu_gyro" site="imu"/>
    <accelerometer name="imu_accel" site="imu"/>
    <force name="left_fts_force" site="left_fts"/>
    <torque name="left_fts_torque" site="left_fts"/>
    <force name="right_fts_force" site="right_fts"/>
    <torque name="right_fts_torque" site="right_fts"/>
  </sensor>
</mujoco>
