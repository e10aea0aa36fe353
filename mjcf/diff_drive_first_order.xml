<!-- First-order differential drive ("treaded vehicle"), after ML4KP's parameterisation.
     tread propagates it analytically (exact arcs); MuJoCo only reads this file for its
     parameters and geometry, and the Python training reads the same file.
       state   (x, y, theta)                      planner step: <option timestep>
       control (v_left, v_right) in m/s           bounds: the actuators' ctrlrange
       v = (v_l + v_r)/2, theta' = (v_r - v_l)/track_width
     Footprint: the convex hull of the robot's geoms seen from above (0.9 m x 0.6 m). -->
<mujoco model="diff_drive_first_order">
  <compiler angle="radian"/>
  <option timestep="0.1"/>
  <size nstack="2000"/>
  <custom>
    <text name="tread:system" data="diff_drive_first_order"/>
    <!-- distance between the track centre lines used by the kinematics (m) -->
    <numeric name="tread:track_width" data="0.6"/>
    <!-- a random control is held for this many steps, inclusive (planner default) -->
    <numeric name="tread:hold_steps" data="1 50"/>
    <!-- goal region: radius in x, y (m) -->
    <numeric name="tread:goal_radius" data="0.5"/>
  </custom>
  <worldbody>
    <body name="base" pos="0 0 0.1">
      <joint name="x" type="slide" axis="1 0 0"/>
      <joint name="y" type="slide" axis="0 1 0"/>
      <joint name="yaw" type="hinge" axis="0 0 1"/>
      <geom name="chassis" type="box" size="0.45 0.24 0.08" rgba="0.2 0.4 0.8 1"/>
      <body name="left_track" pos="0 0.27 0">
        <joint name="left_track" type="hinge" axis="0 1 0"/>
        <geom name="left_track" type="box" size="0.45 0.03 0.1" rgba="0.1 0.1 0.1 1"/>
      </body>
      <body name="right_track" pos="0 -0.27 0">
        <joint name="right_track" type="hinge" axis="0 1 0"/>
        <geom name="right_track" type="box" size="0.45 0.03 0.1" rgba="0.1 0.1 0.1 1"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <!-- controls: track speeds (m/s); the order left, right is the control vector's -->
    <velocity name="left_track" joint="left_track" kv="1" ctrllimited="true" ctrlrange="-0.7 0.7"/>
    <velocity name="right_track" joint="right_track" kv="1" ctrllimited="true" ctrlrange="-0.7 0.7"/>
  </actuator>
</mujoco>
