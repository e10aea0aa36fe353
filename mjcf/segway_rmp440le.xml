<!-- Segway RMP 440 LE: a four-wheel skid-steer platform (not a self-balancing two-wheeler),
     simulated by MuJoCo. Geometry after ML4KP's Bullet model: wheels of radius 0.2667 m and
     width 0.16 m centred at x = +-0.28575 m, y = +-0.501211 m, z = -0.0826 m from the chassis
     frame; chassis about 91 kg.
     Controls: target angular speeds (rad/s) of the left and the right wheel pair, bounds
     [-5, 20] x 0.5. Each pair is one velocity servo on a fixed tendon (the pair's mean speed)
     with a torque limit of 100 N m per wheel, and an equality keeps front and rear wheel of a
     side turning together, as a chain drive does. It turns by skidding: wheel-ground friction
     decides its motion, which is why this robot needs a physics propagator. Wheel joints carry an
     armature of 2 kg m^2 (the reflected inertia of geared hub motors); without it the stiff servo
     and the contacts chatter and the robot barely turns in place. Known artefact: on hard turns
     MuJoCo's soft contacts let the chassis hop by a few millimetres (measured 3-5 mm).
     Tuned for planning speed against the model before (kept in tests/fixtures/dynamics/
     segway_rmp440le_before_tuning.xml; figures in docs/performance.md): the Euler integrator (the implicit one spent 42% of each step differentiating the forces), a
     1/60 s step (3 per planner step; the velocity servos stay stable with the wheels off the
     ground, which needs kv dt / wheel-pair inertia < 2), and one sphere "tyre" per wheel for the
     floor contact (cylinder-plane contacts made 1 to 2 points per wheel). The cylinders still
     meet obstacles: the floor only meets the tyres and the chassis, obstacles (MuJoCo's default
     collision bits) the chassis and the cylinders. Its plans end within the old model's own time
     step error of the old model's (crates/tread-systems/tests/segway.rs).
     The floor is part of the vehicle model (its friction shapes the turn); scenes include this
     file and add obstacles. -->
<mujoco model="segway_rmp440le">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.016666666666666666" integrator="Euler"/>
  <!-- arena sized so mj_copyData stays cheap and snapshots small; contacts: one per tyre, the
       chassis if it tips, plus obstacle contacts in scenes -->
  <size nstack="20000" nconmax="64" njmax="256"/>
  <custom>
    <text name="tread:system" data="mujoco"/>
    <!-- physics steps per planner step: the planner records a state every 0.05 s -->
    <numeric name="tread:substeps" data="3"/>
    <numeric name="tread:hold_steps" data="2 40"/>
    <numeric name="tread:goal_radius" data="0.5"/>
    <!-- wheel radius (m), for the nominal speed = wheel speed x radius -->
    <numeric name="tread:wheel_radius" data="0.2667"/>
    <!-- a state whose chassis tilts more than this from vertical (rad) is invalid: it tipped -->
    <numeric name="tread:max_tilt" data="0.6"/>
  </custom>
  <default>
    <default class="tyre">
      <geom type="sphere" size="0.2667" mass="0" friction="1.0 0.02 0.0001" condim="3" contype="2"
            conaffinity="0" rgba="0 0 0 0" group="3"/>
    </default>
    <default class="wheel">
      <geom type="cylinder" size="0.2667 0.08" euler="1.5707963267948966 0 0" mass="4"
            friction="1.0 0.02 0.0001" condim="3" rgba="0.15 0.15 0.15 1" contype="4" conaffinity="1"/>
      <joint type="hinge" axis="0 1 0" damping="0.05" armature="2"/>
    </default>
  </default>
  <worldbody>
    <geom name="floor" type="plane" size="0 0 0.1" friction="1.0 0.02 0.0001" rgba="0.8 0.8 0.8 1"
          contype="0" conaffinity="3"/>
    <body name="base" pos="0 0 0.3493">
      <freejoint name="root"/>
      <geom name="chassis" type="box" size="0.52 0.38 0.14" mass="91" rgba="0.9 0.5 0.1 1"/>
      <body name="front_left" pos="0.28575 0.501211 -0.0826">
        <joint name="front_left" class="wheel"/>
        <geom name="front_left" class="wheel"/>
        <geom name="front_left_tyre" class="tyre"/>
      </body>
      <body name="rear_left" pos="-0.28575 0.501211 -0.0826">
        <joint name="rear_left" class="wheel"/>
        <geom name="rear_left" class="wheel"/>
        <geom name="rear_left_tyre" class="tyre"/>
      </body>
      <body name="front_right" pos="0.28575 -0.501211 -0.0826">
        <joint name="front_right" class="wheel"/>
        <geom name="front_right" class="wheel"/>
        <geom name="front_right_tyre" class="tyre"/>
      </body>
      <body name="rear_right" pos="-0.28575 -0.501211 -0.0826">
        <joint name="rear_right" class="wheel"/>
        <geom name="rear_right" class="wheel"/>
        <geom name="rear_right_tyre" class="tyre"/>
      </body>
    </body>
  </worldbody>
  <contact>
    <exclude body1="base" body2="front_left"/>
    <exclude body1="base" body2="rear_left"/>
    <exclude body1="base" body2="front_right"/>
    <exclude body1="base" body2="rear_right"/>
  </contact>
  <tendon>
    <fixed name="left_pair">
      <joint joint="front_left" coef="0.5"/>
      <joint joint="rear_left" coef="0.5"/>
    </fixed>
    <fixed name="right_pair">
      <joint joint="front_right" coef="0.5"/>
      <joint joint="rear_right" coef="0.5"/>
    </fixed>
  </tendon>
  <equality>
    <joint joint1="rear_left" joint2="front_left" polycoef="0 1 0 0 0"/>
    <joint joint1="rear_right" joint2="front_right" polycoef="0 1 0 0 0"/>
  </equality>
  <actuator>
    <!-- tendon force F gives each wheel 0.5 F: forcerange 200 = 100 N m per wheel -->
    <velocity name="left_pair" tendon="left_pair" kv="400" ctrlrange="-2.5 10" forcerange="-200 200"/>
    <velocity name="right_pair" tendon="right_pair" kv="400" ctrlrange="-2.5 10" forcerange="-200 200"/>
  </actuator>
</mujoco>
