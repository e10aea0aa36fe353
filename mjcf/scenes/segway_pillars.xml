<!-- Segway scene: a 14 m x 14 m room with a 3 x 3 grid of pillars (radius 0.45 m, 3 m apart),
     crossed diagonally. Obstacles are world-body geoms; tread derives its grid from them. -->
<mujoco model="segway_pillars">
  <include file="../segway_rmp440le.xml"/>
  <custom>
    <numeric name="tread:workspace" data="0 0 14 14"/>
    <numeric name="tread:resolution" data="0.1"/>
    <numeric name="tread:start" data="1.5 1.5 0.785"/>
    <numeric name="tread:goal" data="12.5 12.5"/>
  </custom>
  <default>
    <default class="pillar">
      <geom type="cylinder" size="0.45 0.5" rgba="0.6 0.5 0.5 1"/>
    </default>
  </default>
  <worldbody>
    <geom name="pillar_1" class="pillar" pos="4 4 0.5"/>
    <geom name="pillar_2" class="pillar" pos="7 4 0.5"/>
    <geom name="pillar_3" class="pillar" pos="10 4 0.5"/>
    <geom name="pillar_4" class="pillar" pos="4 7 0.5"/>
    <geom name="pillar_5" class="pillar" pos="7 7 0.5"/>
    <geom name="pillar_6" class="pillar" pos="10 7 0.5"/>
    <geom name="pillar_7" class="pillar" pos="4 10 0.5"/>
    <geom name="pillar_8" class="pillar" pos="7 10 0.5"/>
    <geom name="pillar_9" class="pillar" pos="10 10 0.5"/>
  </worldbody>
</mujoco>
