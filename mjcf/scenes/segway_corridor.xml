<!-- Segway scene: an L-shaped corridor with a turn. The robot is included from its own file;
     obstacles are geoms of the world body (0.6 m tall). tread derives the planner's occupancy
     grid from these geoms (cells of tread:resolution metres), so the two cannot disagree.
       workspace 16 m x 12 m; corridor 3.4 m wide along y = 0..3.4, then 3.6 m wide up x = 11..14.6 -->
<mujoco model="segway_corridor">
  <include file="../segway_rmp440le.xml"/>
  <custom>
    <numeric name="tread:workspace" data="0 0 16 12"/>
    <numeric name="tread:resolution" data="0.1"/>
    <numeric name="tread:start" data="2 1.7 0"/>
    <numeric name="tread:goal" data="12.8 10.5"/>
  </custom>
  <worldbody>
    <geom name="inner_block" type="box" pos="5.5 7.7 0.3" size="5.5 4.3 0.3" rgba="0.5 0.5 0.6 1"/>
    <geom name="east_block" type="box" pos="15.3 7.7 0.3" size="0.7 4.3 0.3" rgba="0.5 0.5 0.6 1"/>
  </worldbody>
</mujoco>
