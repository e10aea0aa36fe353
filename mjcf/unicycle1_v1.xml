<!-- dynobench's unicycle1_v1 (quimortiz/dynobench, models/unicycle1_v1.yaml), for its benchmark problems.
     tread steps it as dynobench does: explicit Euler at <option timestep> (0.1 s), theta wrapped.
       state   (x, y, theta)        control (v, omega): the actuators' ctrlrange
       x' = v cos theta, y' = v sin theta, theta' = omega
     Footprint: dynobench's 0.5 m x 0.25 m box, centred on (x, y). The joints and actuators only
     give MuJoCo a model to load (it checks the file); tread never simulates it. -->
<mujoco model="unicycle1_v1">
  <compiler angle="radian"/>
  <option timestep="0.1"/>
  <custom>
    <text name="tread:system" data="unicycle1"/>
    <!-- a random control is held for this many steps, inclusive (planner default) -->
    <numeric name="tread:hold_steps" data="1 20"/>
    <!-- goal region of the search: radius in x, y (m); a problem's pose goal is then reached to
         its tolerance by the finisher -->
    <numeric name="tread:goal_radius" data="0.5"/>
    <!-- a goal pose's distance: |position| + 0.5 |heading| (dynobench's distance_weights) -->
    <numeric name="tread:goal_weights" data="1 0.5"/>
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
    <!-- controls: forward speed v (m/s), turn rate omega (rad/s) -->
    <velocity name="v" joint="x" kv="1" ctrllimited="true" ctrlrange="0.25 0.5"/>
    <velocity name="omega" joint="yaw" kv="1" ctrllimited="true" ctrlrange="-0.5 0.5"/>
  </actuator>
</mujoco>
