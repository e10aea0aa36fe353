<!-- Segway terrain scene: a 20 m x 20 m field of bumps up to 0.15 m high (the chassis clears
     0.21 m on flat ground), crossed corner to corner. The height field is terrain/bumps.bin
     (seeded; `tread world terrains` writes it again). -->
<mujoco model="segway_bumps">
  <include file="../segway_rmp440le.xml"/>
  <custom>
    <numeric name="tread:workspace" data="0 0 20 20"/>
    <numeric name="tread:resolution" data="0.1"/>
    <!-- a wheel off the ground for longer than this (s) makes a state invalid: the robot is
         hung up on a crest or a bump -->
    <numeric name="tread:max_airborne" data="0.5"/>
    <numeric name="tread:start" data="2 2 0.785"/>
    <numeric name="tread:goal" data="18 18"/>
  </custom>
  <asset>
    <hfield name="bumps" file="terrain/bumps.bin" size="10 10 0.15 0.1"/>
  </asset>
  <worldbody>
    <geom name="bumps" type="hfield" hfield="bumps" pos="10 10 0" contype="0" conaffinity="3"
          friction="1.0 0.02 0.0001" rgba="0.55 0.6 0.45 1"/>
  </worldbody>
</mujoco>
