<!-- Segway terrain scene: a 20 m x 20 m field with a ridge across it, up to 2.5 m high and too
     steep to climb in places, with one lower pass; start on one side, goal on the other. The
     height field is terrain/ridge.bin (seeded; `tread world terrains` writes it again). The
     ground is the robot's floor plane and the height field; neither is an obstacle, and the
     chassis touching either is invalid. -->
<mujoco model="segway_ridge">
  <include file="../segway_rmp440le.xml"/>
  <custom>
    <numeric name="tread:workspace" data="0 0 20 20"/>
    <numeric name="tread:resolution" data="0.1"/>
    <!-- a wheel off the ground for longer than this (s) makes a state invalid: the robot is
         hung up on a crest or a bump -->
    <numeric name="tread:max_airborne" data="0.5"/>
    <numeric name="tread:start" data="4 3 1.5708"/>
    <numeric name="tread:goal" data="16 17"/>
  </custom>
  <asset>
    <hfield name="ridge" file="terrain/ridge.bin" size="10 10 2.5 0.2"/>
  </asset>
  <worldbody>
    <geom name="ridge" type="hfield" hfield="ridge" pos="10 10 0" contype="0" conaffinity="3"
          friction="1.0 0.02 0.0001" rgba="0.55 0.6 0.45 1"/>
  </worldbody>
</mujoco>
