<!-- Segway terrain scene: a 20 m x 20 m valley running east-west, its slopes rising 1.5 m to the
     north and south edges; its flat floor is a patch of low friction (0.3: wet grass, mud) the
     robot must cross from the south slope to the north one. The height field is
     terrain/valley.bin (seeded; `tread world terrains` writes it again); the patch is a thin box
     lying on the floor, named in tread:ground so that it is ground, not an obstacle, with priority 1
     so that its friction, not the tyres' higher one, is the contact's (MuJoCo otherwise takes
     the larger of the two). -->
<mujoco model="segway_valley">
  <include file="../segway_rmp440le.xml"/>
  <custom>
    <numeric name="tread:workspace" data="0 0 20 20"/>
    <numeric name="tread:resolution" data="0.1"/>
    <!-- a wheel off the ground for longer than this (s) makes a state invalid: the robot is
         hung up on a crest or a bump -->
    <numeric name="tread:max_airborne" data="0.5"/>
    <numeric name="tread:start" data="3 3 0"/>
    <numeric name="tread:goal" data="17 17"/>
    <text name="tread:ground" data="slippery_floor"/>
  </custom>
  <asset>
    <hfield name="valley" file="terrain/valley.bin" size="10 10 1.5 0.2"/>
  </asset>
  <worldbody>
    <geom name="valley" type="hfield" hfield="valley" pos="10 10 0" contype="0" conaffinity="3"
          friction="1.0 0.02 0.0001" rgba="0.55 0.6 0.45 1"/>
    <geom name="slippery_floor" type="box" size="10 2 0.002" pos="10 10 0.002" contype="0" conaffinity="3"
          friction="0.3 0.005 0.0001" priority="1" rgba="0.35 0.45 0.6 1"/>
  </worldbody>
</mujoco>
