<!-- dynobench's unicycle2_v0 (quimortiz/dynobench, models/unicycle2_v0.yaml), for its benchmark problems.
     tread steps it as dynobench does: explicit Euler at <option timestep> (0.1 s), theta wrapped.
       state   (x, y, theta, v, omega)   control (a, omega_dot): the actuators' ctrlrange
       x' = v cos theta, y' = v sin theta, theta' = omega, v' = a, omega' = omega_dot;
       (v, omega) bounded by tread:speed_bounds
     Footprint: dynobench's 0.5 m x 0.25 m box, centred on (x, y). The joints and actuators only
     give MuJoCo a model to load (it checks the file); tread never simulates it. -->
<mujoco model="unicycle2_v0">
  <compiler angle="radian"/>
  <option timestep="0.1"/>
  <custom>
    <text name="tread:system" data="unicycle2"/>
    <!-- a random control is held for this many steps, inclusive (planner default) -->
    <numeric name="tread:hold_steps" data="1 20"/>
    <!-- goal region of the search: radius in x, y (m); a problem's pose goal is then reached to
         its tolerance by the finisher -->
    <numeric name="tread:goal_radius" data="0.5"/>
    <!-- a goal pose's distance: |position| + 0.5 |heading| + 0.25 |v| + 0.25 |omega|
         (dynobench's distance_weights) -->
    <numeric name="tread:goal_weights" data="1 0.5 0.25 0.25"/>
    <!-- bounds of the speeds in the state: v_lo v_hi (m/s) omega_lo omega_hi (rad/s) -->
    <numeric name="tread:speed_bounds" data="-0.5 0.5 -0.5 0.5"/>
  </custom>
  <worldbody>
    <body name="base" pos="0 0 0.1">
      <joint name="x" type="slide" axis="1 0 0"/>
      <joint name="y" type="slide" axis="0 1 0"/>
      <joint name="yaw" type="hinge" axis="0 0 1"/>
      <geom name="chassis" type="box" size="0.25 0.125 0.05" rgba="0.85 0.45 0.1 1"/>
    </body>
  </worldbody>
  <actuator>
    <!-- controls: forward acceleration a (m/s^2), turn acceleration omega_dot (rad/s^2) -->
    <motor name="a" joint="x" ctrllimited="true" ctrlrange="-0.25 0.25"/>
    <motor name="omega_dot" joint="yaw" ctrllimited="true" ctrlrange="-0.25 0.25"/>
  </actuator>
</mujoco>
