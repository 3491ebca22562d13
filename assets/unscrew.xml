<!-- CRAFT unscrew scene: two 7-DoF position-controlled arms with parallel grippers facing each
     other across a table. The left gripper holds an electric screwdriver fixed as by a jig (the
     driver body is rigidly attached to the hand, the finger pads squeeze its handle and carry the
     tactile sensors); a screw sits in a threaded fixture; the removed screw goes into the tray.
     Lengths in m, masses in kg. docs/simulator.md describes the scene and its conventions. -->
<mujoco model="craft_unscrew">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.001" iterations="50" integrator="Euler" cone="pyramidal"/>
  <size njmax="600" nconmax="150"/>
  <visual>
    <global offwidth="640" offheight="480"/>
    <quality shadowsize="0" offsamples="0" numslices="12" numstacks="4" numquads="1"/>
    <headlight ambient="0.35 0.35 0.35" diffuse="0.45 0.45 0.45" specular="0.05 0.05 0.05"/>
    <map znear="0.01"/>
  </visual>
  <asset>
    <texture name="table_tex" type="2d" builtin="checker" rgb1="0.55 0.45 0.35" rgb2="0.5 0.41 0.32" width="64" height="64"/>
    <material name="table" texture="table_tex" texrepeat="8 6" rgba="1 1 1 1"/>
    <material name="left_arm_light" rgba="0.85 0.85 0.88 1"/>
    <material name="left_arm_dark" rgba="0.25 0.27 0.3 1"/>
    <material name="right_arm_light" rgba="0.85 0.85 0.88 1"/>
    <material name="right_arm_dark" rgba="0.25 0.27 0.3 1"/>
    <material name="driver_body" rgba="0.9 0.35 0.1 1"/>
    <material name="metal" rgba="0.7 0.7 0.72 1"/>
    <material name="fixture" rgba="0.2 0.35 0.6 1"/>
    <material name="screw" rgba="0.8 0.78 0.6 1"/>
    <material name="tray" rgba="0.2 0.6 0.3 1"/>
    <material name="pad" rgba="0.1 0.1 0.1 1"/>
  </asset>
  <default>
    <geom contype="1" conaffinity="1" friction="1 0.005 0.0001" solref="0.004 1"/>
    <default class="link">
      <geom contype="2" conaffinity="1" density="900"/>
    </default>
    <default class="gripper">
      <geom contype="4" conaffinity="5"/>
    </default>
    <default class="pad">
      <geom type="box" size="0.005 0.011 0.01" contype="4" conaffinity="5" friction="1.5 0.02 0.001"
            condim="4" material="pad" mass="0.05"/>
    </default>
    <!-- The screw head's recess walls: invisible (group 3), massless, and colliding with nothing
         until sim.screw_recess turns them on (conaffinity 8, which only the bit's contype has). -->
    <default class="recess">
      <geom type="box" group="3" contype="0" conaffinity="0" mass="0" condim="1" material="screw"/>
    </default>
    <default class="visual">
      <geom contype="0" conaffinity="0" mass="0"/>
    </default>
    <default class="finger">
      <joint type="slide" range="0 0.045" damping="30" armature="0.01"/>
    </default>
    <default class="j1"><joint damping="40" armature="0.1"/></default>
    <default class="j2"><joint damping="40" armature="0.1"/></default>
    <default class="j3"><joint damping="25" armature="0.05"/></default>
    <default class="j4"><joint damping="25" armature="0.05"/></default>
    <default class="j5"><joint damping="8" armature="0.02"/></default>
    <default class="j6"><joint damping="8" armature="0.02"/></default>
    <default class="j7"><joint damping="4" armature="0.01"/></default>
  </default>
  <worldbody>
    <light name="key" pos="0.2 -0.4 1.6" dir="-0.1 0.25 -1" directional="true" castshadow="false"
           diffuse="0.55 0.55 0.55" specular="0.1 0.1 0.1"/>
    <camera name="global" pos="0 -0.75 0.75" xyaxes="1 0 0 0 0.682 0.731" fovy="55"/>
    <geom name="table" type="box" size="0.8 0.5 0.02" pos="0 0 -0.02" material="table"/>
    <body name="fixture" pos="-0.02 0.08 0">
      <geom name="fixture_px" type="box" size="0.01075 0.025 0.025" pos="0.01425 0 0.025" material="fixture"/>
      <geom name="fixture_nx" type="box" size="0.01075 0.025 0.025" pos="-0.01425 0 0.025" material="fixture"/>
      <geom name="fixture_py" type="box" size="0.0035 0.01075 0.025" pos="0 0.01425 0.025" material="fixture"/>
      <geom name="fixture_ny" type="box" size="0.0035 0.01075 0.025" pos="0 -0.01425 0.025" material="fixture"/>
      <!-- Diagonal walls make the clearance hole an octagon, so the loose screw stands nearly upright. -->
      <geom type="box" size="0.003 0.003 0.025" pos="0.004525 0.004525 0.025" quat="0.92388 0 0 0.38268" material="fixture"/>
      <geom type="box" size="0.003 0.003 0.025" pos="-0.004525 -0.004525 0.025" quat="0.92388 0 0 0.38268" material="fixture"/>
      <geom type="box" size="0.003 0.003 0.025" pos="0.004525 -0.004525 0.025" quat="0.92388 0 0 -0.38268" material="fixture"/>
      <geom type="box" size="0.003 0.003 0.025" pos="-0.004525 0.004525 0.025" quat="0.92388 0 0 -0.38268" material="fixture"/>
      <!-- The last thread turn the loosened screw rests on; collides only once the screw is out. -->
      <geom name="thread_stop" type="box" size="0.0035 0.0035 0.002" pos="0 0 0.034" contype="0"
            conaffinity="0" material="fixture"/>
      <site name="hole_top" pos="0 0 0.05" size="0.002"/>
    </body>
    <body name="screw" pos="-0.02 0.08 0.05">
      <freejoint name="screw"/>
      <geom name="screw_head" type="cylinder" size="0.008 0.003" pos="0 0 0.003" material="screw"
            mass="0.006" condim="4" friction="1.2 0.02 0.001"/>
      <geom name="screw_slot" class="visual" type="box" size="0.0065 0.0009 0.0004" pos="0 0 0.0058" rgba="0.2 0.2 0.2 1"/>
      <geom name="screw_shank" type="cylinder" size="0.003 0.011" pos="0 0 -0.011" material="screw" mass="0.004"/>
      <site name="screw_head_top" pos="0 0 0.006" size="0.002"/>
      <!-- Recess: an octagonal funnel standing on the head top, walls 30 deg from the axis, 2.5 mm
           tall, 2.44 mm from the axis at the top face: the 2.5 mm bit tip resting on the head has
           1.0 mm of play before a wall stops it, and a tip that lands inside the 3.9 mm mouth slides in. -->
      <geom name="screw_recess_0" class="recess" size="0.00201 0.00025 0.00144" pos="0.00338157 0 0.007125" xyaxes="0 1 0 0.866025 0 -0.5"/>
      <geom name="screw_recess_1" class="recess" size="0.00201 0.00025 0.00144" pos="0.00239113 0.00239113 0.007125" xyaxes="-0.707107 0.707107 0 0.612372 0.612372 -0.5"/>
      <geom name="screw_recess_2" class="recess" size="0.00201 0.00025 0.00144" pos="0 0.00338157 0.007125" xyaxes="-1 0 0 0 0.866025 -0.5"/>
      <geom name="screw_recess_3" class="recess" size="0.00201 0.00025 0.00144" pos="-0.00239113 0.00239113 0.007125" xyaxes="-0.707107 -0.707107 0 -0.612372 0.612372 -0.5"/>
      <geom name="screw_recess_4" class="recess" size="0.00201 0.00025 0.00144" pos="-0.00338157 0 0.007125" xyaxes="0 -1 0 -0.866025 0 -0.5"/>
      <geom name="screw_recess_5" class="recess" size="0.00201 0.00025 0.00144" pos="-0.00239113 -0.00239113 0.007125" xyaxes="0.707107 -0.707107 0 -0.612372 -0.612372 -0.5"/>
      <geom name="screw_recess_6" class="recess" size="0.00201 0.00025 0.00144" pos="0 -0.00338157 0.007125" xyaxes="1 0 0 0 -0.866025 -0.5"/>
      <geom name="screw_recess_7" class="recess" size="0.00201 0.00025 0.00144" pos="0.00239113 -0.00239113 0.007125" xyaxes="0.707107 0.707107 0 0.612372 -0.612372 -0.5"/>
    </body>
    <body name="tray" pos="0.16 -0.12 0">
      <geom name="tray_floor" type="box" size="0.04 0.04 0.0025" pos="0 0 0.0025" material="tray"/>
      <geom type="box" size="0.003 0.04 0.0125" pos="0.037 0 0.0125" material="tray"/>
      <geom type="box" size="0.003 0.04 0.0125" pos="-0.037 0 0.0125" material="tray"/>
      <geom type="box" size="0.034 0.003 0.0125" pos="0 0.037 0.0125" material="tray"/>
      <geom type="box" size="0.034 0.003 0.0125" pos="0 -0.037 0.0125" material="tray"/>
      <site name="tray_center" pos="0 0 0.005" size="0.002"/>
    </body>
    <body name="left_base" pos="-0.40 0 0" quat="1 0 0 0">
      <geom class="link" type="cylinder" size="0.065 0.06" pos="0 0 0.06" material="left_arm_dark"/>
      <body name="left_link1" pos="0 0 0.12">
        <joint name="left_j1" class="j1" axis="0 0 1" range="-2.9 2.9"/>
        <geom class="link" type="capsule" fromto="0 0 0 0 0 0.08" size="0.048" material="left_arm_light"/>
        <body name="left_link2" pos="0 0 0.08">
          <joint name="left_j2" class="j2" axis="0 1 0" range="-1.9 1.9"/>
          <geom class="link" type="capsule" fromto="0 0 0 0 0 0.16" size="0.042" material="left_arm_dark"/>
          <body name="left_link3" pos="0 0 0.16">
            <joint name="left_j3" class="j3" axis="0 0 1" range="-2.9 2.9"/>
            <geom class="link" type="capsule" fromto="0 0 0 0 0 0.15" size="0.036" material="left_arm_light"/>
            <body name="left_link4" pos="0 0 0.15">
              <joint name="left_j4" class="j4" axis="0 1 0" range="-0.2 2.9"/>
              <geom class="link" type="capsule" fromto="0 0 0 0 0 0.13" size="0.032" material="left_arm_dark"/>
              <body name="left_link5" pos="0 0 0.13">
                <joint name="left_j5" class="j5" axis="0 0 1" range="-2.9 2.9"/>
                <geom class="link" type="capsule" fromto="0 0 0 0 0 0.12" size="0.028" material="left_arm_light"/>
                <body name="left_link6" pos="0 0 0.12">
                  <joint name="left_j6" class="j6" axis="0 1 0" range="-2.1 2.1"/>
                  <geom class="link" type="capsule" fromto="0 0 0 0 0 0.05" size="0.026" material="left_arm_dark"/>
                  <body name="left_link7" pos="0 0 0.05">
                    <joint name="left_j7" class="j7" axis="0 0 1" range="-2.9 2.9"/>
                    <geom class="link" type="capsule" fromto="0 0 0 0 0 0.02" size="0.024" material="left_arm_light"/>
                    <body name="left_hand" pos="0 0 0.02">
                      <geom class="gripper" type="box" size="0.05 0.024 0.012" material="left_arm_dark" mass="0.3"/>
                      <body name="left_finger_a" pos="0 0 0.012">
                        <joint name="left_finger_a" class="finger" axis="1 0 0"/>
                        <geom name="left_pad_a" class="pad" pos="0.006 0 0.04"/>
                        <geom class="gripper" type="box" size="0.006 0.012 0.006" pos="0.012 0 0.004" material="left_arm_light" mass="0.02"/>
                      </body>
                      <body name="left_finger_b" pos="0 0 0.012">
                        <joint name="left_finger_b" class="finger" axis="-1 0 0"/>
                        <geom name="left_pad_b" class="pad" pos="-0.006 0 0.04"/>
                        <geom class="gripper" type="box" size="0.006 0.012 0.006" pos="-0.012 0 0.004" material="left_arm_light" mass="0.02"/>
                      </body>
                      <body name="driver" pos="0 0 0">
                        <geom name="driver_handle" class="gripper" type="cylinder" size="0.016 0.06" pos="0 0 0.072" material="driver_body" mass="0.25"/>
                        <geom name="driver_motor" class="visual" type="cylinder" size="0.02 0.02" pos="0 0 -0.01" material="driver_body"/>
                        <geom name="driver_chuck" class="gripper" type="cylinder" size="0.008 0.01" pos="0 0 0.142" material="metal" mass="0.03"/>
                        <geom name="driver_bit" class="gripper" contype="12" type="capsule" fromto="0 0 0.152 0 0 0.2" size="0.0025" material="metal" mass="0.01" condim="1"/>
                        <site name="left_tcp" pos="0 0 0.2025" size="0.002"/>
                      </body>
                      <camera name="left_wrist" pos="0 -0.065 0.02" xyaxes="1 0 0 0 -0.958 0.287" fovy="70"/>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
    <body name="right_base" pos="0.40 0 0" quat="0 0 0 1">
      <geom class="link" type="cylinder" size="0.065 0.06" pos="0 0 0.06" material="right_arm_dark"/>
      <body name="right_link1" pos="0 0 0.12">
        <joint name="right_j1" class="j1" axis="0 0 1" range="-2.9 2.9"/>
        <geom class="link" type="capsule" fromto="0 0 0 0 0 0.08" size="0.048" material="right_arm_light"/>
        <body name="right_link2" pos="0 0 0.08">
          <joint name="right_j2" class="j2" axis="0 1 0" range="-1.9 1.9"/>
          <geom class="link" type="capsule" fromto="0 0 0 0 0 0.16" size="0.042" material="right_arm_dark"/>
          <body name="right_link3" pos="0 0 0.16">
            <joint name="right_j3" class="j3" axis="0 0 1" range="-2.9 2.9"/>
            <geom class="link" type="capsule" fromto="0 0 0 0 0 0.15" size="0.036" material="right_arm_light"/>
            <body name="right_link4" pos="0 0 0.15">
              <joint name="right_j4" class="j4" axis="0 1 0" range="-0.2 2.9"/>
              <geom class="link" type="capsule" fromto="0 0 0 0 0 0.13" size="0.032" material="right_arm_dark"/>
              <body name="right_link5" pos="0 0 0.13">
                <joint name="right_j5" class="j5" axis="0 0 1" range="-2.9 2.9"/>
                <geom class="link" type="capsule" fromto="0 0 0 0 0 0.12" size="0.028" material="right_arm_light"/>
                <body name="right_link6" pos="0 0 0.12">
                  <joint name="right_j6" class="j6" axis="0 1 0" range="-2.1 2.1"/>
                  <geom class="link" type="capsule" fromto="0 0 0 0 0 0.05" size="0.026" material="right_arm_dark"/>
                  <body name="right_link7" pos="0 0 0.05">
                    <joint name="right_j7" class="j7" axis="0 0 1" range="-2.9 2.9"/>
                    <geom class="link" type="capsule" fromto="0 0 0 0 0 0.02" size="0.024" material="right_arm_light"/>
                    <body name="right_hand" pos="0 0 0.02">
                      <geom class="gripper" type="box" size="0.05 0.024 0.012" material="right_arm_dark" mass="0.3"/>
                      <body name="right_finger_a" pos="0 0 0.012">
                        <joint name="right_finger_a" class="finger" axis="1 0 0"/>
                        <geom name="right_pad_a" class="pad" pos="0.006 0 0.04"/>
                        <geom class="gripper" type="box" size="0.006 0.012 0.006" pos="0.012 0 0.004" material="right_arm_light" mass="0.02"/>
                      </body>
                      <body name="right_finger_b" pos="0 0 0.012">
                        <joint name="right_finger_b" class="finger" axis="-1 0 0"/>
                        <geom name="right_pad_b" class="pad" pos="-0.006 0 0.04"/>
                        <geom class="gripper" type="box" size="0.006 0.012 0.006" pos="-0.012 0 0.004" material="right_arm_light" mass="0.02"/>
                      </body>
                      <site name="right_tcp" pos="0 0 0.052" size="0.002"/>
                      <!-- Aimed between the fingers, so that the loose screw stays in view until they close. -->
                      <camera name="right_wrist" pos="0 -0.05 0" xyaxes="1 0 0 0 -0.766 0.643" fovy="70"/>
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
  <equality>
    <!-- Holds the screw in its thread; the simulator moves relpose along the helix each step. -->
    <weld name="thread" body1="fixture" body2="screw" solref="0.004 1"/>
  </equality>
  <actuator>
    <position name="left_j1" joint="left_j1" kp="800" forcerange="-120 120"/>
    <position name="left_j2" joint="left_j2" kp="800" forcerange="-120 120"/>
    <position name="left_j3" joint="left_j3" kp="500" forcerange="-120 120"/>
    <position name="left_j4" joint="left_j4" kp="500" forcerange="-120 120"/>
    <position name="left_j5" joint="left_j5" kp="200" forcerange="-120 120"/>
    <position name="left_j6" joint="left_j6" kp="200" forcerange="-120 120"/>
    <position name="left_j7" joint="left_j7" kp="100" forcerange="-120 120"/>
    <position name="left_finger_a" joint="left_finger_a" kp="2000" forcerange="-40 40"/>
    <position name="left_finger_b" joint="left_finger_b" kp="2000" forcerange="-40 40"/>
    <position name="right_j1" joint="right_j1" kp="800" forcerange="-120 120"/>
    <position name="right_j2" joint="right_j2" kp="800" forcerange="-120 120"/>
    <position name="right_j3" joint="right_j3" kp="500" forcerange="-120 120"/>
    <position name="right_j4" joint="right_j4" kp="500" forcerange="-120 120"/>
    <position name="right_j5" joint="right_j5" kp="200" forcerange="-120 120"/>
    <position name="right_j6" joint="right_j6" kp="200" forcerange="-120 120"/>
    <position name="right_j7" joint="right_j7" kp="100" forcerange="-120 120"/>
    <position name="right_finger_a" joint="right_finger_a" kp="2000" forcerange="-40 40"/>
    <position name="right_finger_b" joint="right_finger_b" kp="2000" forcerange="-40 40"/>
  </actuator>
</mujoco>
