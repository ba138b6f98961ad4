<!--
  dcil's Fetch shelf scene: one box on a table, a 2 × 2 shelf with two hinged doors, the Fetch
  arm driven by 7 joint torques and 2 position-controlled fingers. Written for dcil from the
  dimensions of Go-Explore's teleOp_boxes_1 (target compartment 1000), rotated into the frame
  of the gymnasium-robotics Fetch model, whose base faces +x at (0.2869, 0.2641): a point
  (x, y) of Go-Explore's world is (0.2869 + (y − 0.27), 0.2641 − (x − 0.3)) here.
  {ASSETS} is the directory ci.sh fills from the gymnasium-robotics wheel (robot model, meshes).
  Its mocap weld (equality 0) is switched off at load time: the arm moves by torques only.
-->
<mujoco model="dcil-fetch-shelf">
  <compiler angle="radian" coordinate="local" meshdir="{ASSETS}/stls/fetch" texturedir="{ASSETS}/textures"/>
  <option timestep="0.002">
    <flag warmstart="enable"/>
  </option>

  <include file="{ASSETS}/fetch/shared.xml"/>

  <default>
    <default class="board">
      <geom type="box" rgba="0.55 0.4 0.25 1" condim="3"/>
    </default>
  </default>

  <worldbody>
    <geom name="floor" pos="0.5 0.5 0" size="3 3 1" type="plane" condim="3" material="floor_mat"/>
    <light directional="true" ambient="0.2 0.2 0.2" diffuse="0.8 0.8 0.8" pos="0 0 4" dir="0 0 -1"/>

    <include file="{ASSETS}/fetch/robot.xml"/>

    <!-- Table: 1.6 × 1.0 top at z = 0.5 in front of the robot (Go-Explore (0.3, 1, 0.5)). -->
    <body name="table" pos="1.0169 0.2641 0.475">
      <geom name="table" type="box" size="0.5 0.8 0.025" mass="2000" material="table_mat"/>
    </body>

    <!-- Shelf, standing on the table's far end like Go-Explore's: two columns (open, and
         behind doors), two rows; the compartments are Go-Explore's annotation boxes, opening
         towards the robot (-y). -->
    <body name="shelf" pos="0 0 0">
      <geom class="board" name="shelf_bottom" pos="0.502 1.014 0.53" size="0.655 0.25 0.03"/>
      <geom class="board" name="shelf_middle" pos="0.502 1.014 1.13" size="0.655 0.25 0.03"/>
      <geom class="board" name="shelf_top" pos="0.502 1.014 1.73" size="0.655 0.25 0.03"/>
      <geom class="board" name="shelf_back" pos="0.502 1.294 1.13" size="0.655 0.03 0.63"/>
      <geom class="board" name="shelf_left" pos="-0.153 1.014 1.13" size="0.03 0.25 0.6"/>
      <geom class="board" name="shelf_divider" pos="0.502 1.014 1.13" size="0.03 0.25 0.6"/>
      <geom class="board" name="shelf_right" pos="1.157 1.014 1.13" size="0.03 0.25 0.6"/>
    </body>

    <!-- The compartments the task names (Go-Explore's annotation boxes; no collision). Target
         1000 is inside_0: lower row, open column. -->
    <site name="inside_0" type="box" pos="0.1744 1.0141 0.83" size="0.2975 0.25 0.27" rgba="0 1 0 0.1"/>
    <site name="inside_1" type="box" pos="0.1744 1.0141 1.43" size="0.2975 0.25 0.27" rgba="0 1 0 0.1"/>
    <site name="inside_2" type="box" pos="0.8294 1.0141 0.83" size="0.2975 0.25 0.27" rgba="0 0 1 0.1"/>
    <site name="inside_3" type="box" pos="0.8294 1.0141 1.43" size="0.2975 0.25 0.27" rgba="0 0 1 0.1"/>

    <!-- Doors over the closed column, hinged at its divider side (0 to 2.57 rad, damping 1,
         friction loss 2), each with a latch sliding up (0 to 0.15 m, friction loss 10):
         door1/latch1 the lower, door/latch the upper, as Go-Explore names them. -->
    <body name="door1" pos="0.532 0.749 0.83">
      <joint name="door1_hinge" type="hinge" axis="0 0 -1" range="0 2.57" damping="1" frictionloss="2"/>
      <geom class="board" name="door1" pos="0.2975 0 0" size="0.2975 0.01 0.27" mass="1"/>
      <body name="latch1" pos="0.55 -0.03 0">
        <joint name="latch1_slide" type="slide" axis="0 0 1" range="0 0.15" frictionloss="10"/>
        <geom name="latch1" type="box" size="0.02 0.02 0.05" rgba="0.8 0.8 0.2 1" mass="0.1"/>
      </body>
    </body>
    <body name="door" pos="0.532 0.749 1.43">
      <joint name="door_hinge" type="hinge" axis="0 0 -1" range="0 2.57" damping="1" frictionloss="2"/>
      <geom class="board" name="door" pos="0.2975 0 0" size="0.2975 0.01 0.27" mass="1"/>
      <body name="latch" pos="0.55 -0.03 0">
        <joint name="latch_slide" type="slide" axis="0 0 1" range="0 0.15" frictionloss="10"/>
        <geom name="latch" type="box" size="0.02 0.02 0.05" rgba="0.8 0.8 0.2 1" mass="0.1"/>
      </body>
    </body>

    <!-- The box (Go-Explore obj0: half-size 0.1 × 0.03 × 0.03 at (0.9, 0.7, 0.6), yaw −0.4). -->
    <body name="obj0" pos="0.7169 -0.3359 0.6" euler="0 0 -1.9708">
      <freejoint name="obj0"/>
      <geom name="obj0" type="box" size="0.1 0.03 0.03" mass="0.4" condim="4" rgba="0.9 0.2 0.2 1" friction="1 0.05 0.01"/>
    </body>
  </worldbody>

  <actuator>
    <!-- Joint torques, shoulder pan to wrist roll, as Go-Explore's ranges (N·m, gear 1). -->
    <motor name="shoulder_pan" joint="robot0:shoulder_pan_joint" ctrlrange="-33.82 33.82" ctrllimited="true"/>
    <motor name="shoulder_lift" joint="robot0:shoulder_lift_joint" ctrlrange="-131.76 131.76" ctrllimited="true"/>
    <motor name="upperarm_roll" joint="robot0:upperarm_roll_joint" ctrlrange="-76.94 76.94" ctrllimited="true"/>
    <motor name="elbow_flex" joint="robot0:elbow_flex_joint" ctrlrange="-66.18 66.18" ctrllimited="true"/>
    <motor name="forearm_roll" joint="robot0:forearm_roll_joint" ctrlrange="-29.35 29.35" ctrllimited="true"/>
    <motor name="wrist_flex" joint="robot0:wrist_flex_joint" ctrlrange="-25.70 25.70" ctrllimited="true"/>
    <motor name="wrist_roll" joint="robot0:wrist_roll_joint" ctrlrange="-7.36 7.36" ctrllimited="true"/>
    <!-- Fingers: position actuators, 0 to 0.05 m. -->
    <position name="r_finger" joint="robot0:r_gripper_finger_joint" kp="10000" ctrlrange="0 0.05" ctrllimited="true"/>
    <position name="l_finger" joint="robot0:l_gripper_finger_joint" kp="10000" ctrlrange="0 0.05" ctrllimited="true"/>
  </actuator>
</mujoco>
