<!-- Second-order differential drive, after ML4KP's parameterisation. tread propagates it
     analytically (RK4 at the planner step); MuJoCo only reads this file for its parameters and
     geometry, and the Python training reads the same file.
       state   (x, y, theta, v_left, v_right)     planner step: <option timestep>
       control (a_left, a_right) in m/s^2         bounds: the actuators' ctrlrange
       v_l' = a_l, v_r' = a_r, v = (v_l + v_r)/2, theta' = (v_r - v_l)/track_width
     The track speeds must stay within tread:track_speed_limit: a trajectory that leaves that
     state bound is invalid. Footprint: convex hull of the geoms from above (0.9 m x 0.6 m). -->
<mujoco model="diff_drive_second_order">
  <compiler angle="radian"/>
  <option timestep="0.1"/>
  <size nstack="2000"/>
  <custom>
    <text name="tread:system" data="diff_drive_second_order"/>
    <numeric name="tread:track_width" data="0.6"/>
    <!-- bound on each track speed (m/s), a state bound -->
    <numeric name="tread:track_speed_limit" data="0.7"/>
    <!-- RK4 substeps per planner step -->
    <numeric name="tread:substeps" data="1"/>
    <numeric name="tread:hold_steps" data="1 50"/>
    <numeric name="tread:goal_radius" data="0.5"/>
  </custom>
  <worldbody>
    <body name="base" pos="0 0 0.1">
      <joint name="x" type="slide" axis="1 0 0"/>
      <joint name="y" type="slide" axis="0 1 0"/>
      <joint name="yaw" type="hinge" axis="0 0 1"/>
      <geom name="chassis" type="box" size="0.45 0.24 0.08" rgba="0.8 0.4 0.2 1"/>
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
    <!-- controls: track accelerations (m/s^2), order left, right -->
    <motor name="left_track" joint="left_track" ctrllimited="true" ctrlrange="-0.2 0.2"/>
    <motor name="right_track" joint="right_track" ctrllimited="true" ctrlrange="-0.2 0.2"/>
  </actuator>
</mujoco>
