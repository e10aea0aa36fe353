<!-- Segway scene: a wall across a 14 m x 10 m field with one 2.2 m gap (the robot is 1.16 m
     wide), and a rotated crate behind it. Obstacles are world-body geoms; tread derives its grid
     from them. -->
<mujoco model="segway_gap">
  <include file="../segway_rmp440le.xml"/>
  <custom>
    <numeric name="tread:workspace" data="0 0 14 10"/>
    <numeric name="tread:resolution" data="0.1"/>
    <numeric name="tread:start" data="2 2 1.571"/>
    <numeric name="tread:goal" data="12 8"/>
  </custom>
  <worldbody>
    <geom name="wall_south" type="box" pos="7 1.95 0.4" size="0.2 1.95 0.4" rgba="0.5 0.5 0.6 1"/>
    <geom name="wall_north" type="box" pos="7 8.05 0.4" size="0.2 1.95 0.4" rgba="0.5 0.5 0.6 1"/>
    <geom name="crate" type="box" pos="10 5 0.3" size="0.6 0.6 0.3" euler="0 0 0.5" rgba="0.7 0.5 0.3 1"/>
  </worldbody>
</mujoco>
