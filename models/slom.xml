<!-- SLOM hopper: springy-legged offset-mass one-legged hopping robot (Sayyad, chapter 2, 4).
     The robot only; scene.xml adds the ground, the light and a camera.
     Planar: the torso moves in x-z and pitches about -y; the pitch angle is the thesis's
     theta (leg angle from the horizontal).  Every physical number here is Table 2.1 / 4.2;
     the engine writes each from slom_mj.params.Params through MjSpec (and warns when this
     file says otherwise), and a test checks that these defaults equal Params().
     qpos0 is the nominal fixed point standing on the origin (the joints' ref).
     See models/README.md. -->
<mujoco model="slom">
  <compiler angle="radian" autolimits="true" inertiafromgeom="false"/>
  <option timestep="0.0005" integrator="implicitfast" cone="elliptic" gravity="0 0 -9.81"/>
  <size memory="1M"/>


  <default>
    <default class="collision">
      <geom contype="1" conaffinity="1" condim="3" group="3"
            solref="0.001 1" solimp="0.99 0.999 0.001 0.5 2"/>
    </default>
    <!-- the torso's and the leg's hull: only for a model stepped on its own (the viewer), so a
         fall lands on the floor; the engines switch them off (the thesis's hopper touches the
         ground with its foot alone, and a stride that would need more has failed) -->
    <default class="hull">
      <geom contype="2" conaffinity="0" condim="3" group="3" density="0"/>
    </default>
    <default class="visual">
      <geom contype="0" conaffinity="0" group="1" density="0"/>
    </default>
  </default>

  <asset>
    <material name="torso" rgba="0.15 0.35 0.75 1"/>
    <material name="leg" rgba="0.85 0.45 0.10 1"/>
    <material name="spring" rgba="0.20 0.70 0.30 1"/>
    <material name="rotor" rgba="0.80 0.15 0.15 1"/>
  </asset>

  <worldbody>
    <!-- at qpos0 (the joints' ref) the hopper stands at the nominal fixed point: body CG at
         (x_b, y_b) = (0.0124297, 0.65753), theta = 1.39925, the foot on the origin; the engine
         works with ref = 0 and the torso frame at the origin (it rewrites both) -->
    <body name="torso" pos="0.0124297 0 0.65753" quat="0.76508372 0 -0.64393083 0">
      <joint name="root_x" type="slide" axis="1 0 0" ref="0.0124297"/>
      <joint name="root_z" type="slide" axis="0 0 1" ref="0.65753"/>
      <!-- pitch = theta: the torso frame's x axis is the leg axis (foot to D) -->
      <joint name="pitch" type="hinge" axis="0 -1 0" ref="1.39925"/>
      <!-- m_b - m_r on the torso, I_b about the CG (the rotor hinge sits at the CG) -->
      <inertial pos="0 0 0" mass="2.5" diaginertia="0.8 0.8 0.8"/>
      <camera name="track" mode="trackcom" pos="0 -2.2 0.2" xyaxes="1 0 0 0 0.3 1"/>
      <site name="body_cg" pos="0 0 0" size="0.01"/>
      <!-- the body housing: from the stop (L_LB below D) to the top (L_UB above D), offset d -->
      <geom name="housing" class="visual" type="box" size="0.2 0.012 0.03" pos="0.05 0.035 -0.1"
            material="torso" rgba="0.15 0.35 0.75 0.85"/>
      <geom name="offset_link" class="visual" type="capsule" fromto="0 0 0 0 0 -0.1" size="0.012"
            material="torso"/>
      <geom name="body_mass" class="visual" type="sphere" size="0.06" material="torso"/>
      <geom name="housing_hull" class="hull" type="box" size="0.2 0.012 0.03" pos="0.05 0.035 -0.1"/>
      <geom name="body_hull" class="hull" type="sphere" size="0.06"/>

      <body name="rotor" pos="0 0 0">
        <joint name="rotor" type="hinge" axis="0 -1 0"/>
        <inertial pos="0 0 0" mass="0.5" diaginertia="0.005 0.005 0.005"/>
        <geom name="wheel" class="visual" type="cylinder" size="0.1 0.008" pos="0 -0.05 0"
              euler="1.5707963 0 0" material="rotor" rgba="0.8 0.15 0.15 0.6"/>
        <geom name="wheel_mark" class="visual" type="box" size="0.1 0.01 0.012" pos="0 -0.06 0"
              rgba="1 1 1 1"/>
      </body>

      <!-- the leg: its frame sits at the foot tip when l = L_to; the slide coordinate is
           l - L_to (>= 0 would pass the stop); spring K_s with springref = delta, so the
           joint's spring force is -K_s (l - L_0) -->
      <body name="leg" pos="-0.65 0 -0.1">
        <joint name="leg" type="slide" axis="-1 0 0" stiffness="2000" springref="0.002"
               range="-0.2 0" margin="1e-6" solreflimit="0.001 1"
               solimplimit="0.99 0.999 0.001 0.5 2"/>
        <inertial pos="0.25 0 0" mass="0.3" diaginertia="0.008 0.008 0.008"/>
        <geom name="leg_rod" class="visual" type="capsule" fromto="0 0 0 0.5 0 0" size="0.014"
              material="leg"/>
        <geom name="spring_coil" class="visual" type="cylinder" fromto="0.5 0 0 0.65 0 0"
              size="0.022" material="spring" rgba="0.2 0.75 0.3 1"/>
        <geom name="foot" class="collision" type="sphere" size="0.0001" priority="1"
              friction="2 0.005 0.0001" margin="1e-6" rgba="0.1 0.1 0.1 1" group="0"/>
        <geom name="foot_visual" class="visual" type="sphere" size="0.012" rgba="0.1 0.1 0.1 1"/>
        <!-- from 3 cm above the foot tip: the foot alone touches the ground in a stance -->
        <geom name="leg_hull" class="hull" type="capsule" fromto="0.03 0 0 0.65 0 0" size="0.014"/>
        <site name="foot_tip" pos="0 0 0" size="0.005"/>
      </body>
    </body>
  </worldbody>

  <equality>
    <!-- the latch: holds the leg coordinate at eq_data[0] (set by the engine) in flight
         phases 1 and 3; released by the landing -->
    <joint name="latch" joint1="leg" polycoef="0 0 0 0 0" active="false"
           solref="0.001 1" solimp="0.99 0.999 0.001 0.5 2"/>
  </equality>

  <actuator>
    <!-- the linear leg actuator (flight phase 2 retraction and the latch), force along l -->
    <motor name="leg_actuator" joint="leg" gear="1" ctrllimited="false"/>
    <!-- the reaction wheel: ctrl is the thesis's tau on the theta equation; the motor acts on
         the rotor with -tau (I_r w_r' = -tau, 4.2) -->
    <motor name="wheel_motor" joint="rotor" gear="-1" ctrlrange="-4 4"/>
  </actuator>

  <keyframe>
    <!-- nominal fixed point at Delta s = 0.05 m (Table 2.3): standard position, foot at
         the origin.  qpos: root_x root_z pitch rotor leg (l - L_to); qvel likewise, the rotor
         at rest in space (its hinge rate is -thetadot).  tests/test_mujoco_engine.py checks
         these against the reference engine's fixed point. -->
    <key name="fixed_point" qpos="0.0124297 0.65753 1.39925 0 0"
         qvel="0.402691 2.87824 0.145486 -0.145486 2.91929"/>
  </keyframe>
</mujoco>
