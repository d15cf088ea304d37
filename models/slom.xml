<!-- SLOM hopper: springy-legged offset-mass one-legged hopping robot (Sayyad, chapter 2, 4).
     The robot only; scene.xml adds the ground, the light and a camera.
     Planar: the torso slides along the world's x and z and pitches about -y; the pitch
     angle is the thesis's theta (leg angle from the horizontal).  qpos is the engines' own
     coordinates: (x_b, y_b, theta, rotor angle, l - L_to), the torso's CG in the world, every
     joint's ref 0; qpos0 is that origin (the CG at the world's origin, the leg horizontal),
     so start from a keyframe: "gait" (the nominal gait at its standard position, entering
     flight phase 1) or "stand" (at rest on its foot).  Every physical number here is Table
     2.1 / 4.2 (the engines write each from slom_mj.params.Params through MjSpec, and warn
     when this file says otherwise); a test checks that the engines' model at Params() has
     this file's bodies, joints, masses and inertias.  See models/README.md. -->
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
    <!-- the torso's frame is the world's at qpos0: the root slides move its CG along the
         world's x and z, and the pitch turns its x axis, the leg axis (foot to D), to
         (cos theta, 0, sin theta) -->
    <body name="torso">
      <joint name="root_x" type="slide" axis="1 0 0"/>
      <joint name="root_z" type="slide" axis="0 0 1"/>
      <joint name="pitch" type="hinge" axis="0 -1 0"/>
      <!-- m_b - m_r on the torso, I_b about the CG (the rotor hinge sits at the CG) -->
      <inertial pos="0 0 0" mass="2.5" diaginertia="0.8 0.8 0.8"/>
      <!-- follows the centre of mass from the side, framing the whole hopper -->
      <camera name="track" mode="trackcom" pos="0 -2.4 -0.1" xyaxes="1 0 0 0 0 1"/>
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
           joint's spring force is -K_s (l - L_0); its range reaches Delta s_max + 0.1 m
           below the stop -->
      <body name="leg" pos="-0.65 0 -0.1">
        <joint name="leg" type="slide" axis="-1 0 0" stiffness="2000" springref="0.002"
               range="-0.3 0" margin="1e-6" solreflimit="0.001 1"
               solimplimit="0.99 0.999 0.001 0.5 2"/>
        <inertial pos="0.25 0 0" mass="0.3" diaginertia="0.008 0.008 0.008"/>
        <geom name="leg_rod" class="visual" type="capsule" fromto="0 0 0 0.5 0 0" size="0.014"
              material="leg"/>
        <geom name="spring_coil" class="visual" type="cylinder" fromto="0.5 0 0 0.65 0 0"
              size="0.022" material="spring" rgba="0.2 0.75 0.3 1"/>
        <geom name="foot" class="collision" type="sphere" size="0.0001" priority="1"
              friction="100 0.005 0.0001" margin="1e-6" rgba="0.1 0.1 0.1 1" group="0"/>
        <geom name="foot_visual" class="visual" type="sphere" size="0.012" rgba="0.1 0.1 0.1 1"/>
        <!-- from 3 cm above the foot tip: the foot alone touches the ground in a stance -->
        <geom name="leg_hull" class="hull" type="capsule" fromto="0.03 0 0 0.65 0 0" size="0.014"/>
        <site name="foot_tip" pos="0 0 0" size="0.005"/>
      </body>
    </body>
  </worldbody>

  <equality>
    <!-- the latch: holds the leg coordinate at eq_data[0] (0: the stop, l = L_to) in flight
         phases 1 and 3; released by the landing.  Engaged here, so that the keyframes step
         as flight phase 1 does; the engines start each stride with it released and switch it -->
    <joint name="latch" joint1="leg" polycoef="0 0 0 0 0" active="true"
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
    <!-- qpos: root_x root_z pitch rotor leg = x_b, y_b, theta, rotor angle, l - L_to; qvel
         likewise (the rotor's hinge rate is w_r - thetadot).
         "gait": the nominal gait (Delta s = 0.05 m, Table 2.3) at its standard position, the
         foot on the origin, just after the take-off impact has stopped the leg at L_to: the
         state flight phase 1 starts from, the rotor at rest in space.  Stepped from here
         (the latch holds the leg) the hopper flies as the engines' flight phase 1 does;
         nothing retracts the leg, so it lands with the leg at L_to and, uncontrolled, falls.
         "stand": at rest on its foot with the leg at L_to, the whole CG over the foot.
         tests/test_model_file.py computes both from the reference model. -->
    <key name="gait" qpos="0.0124297208613 0.657529848782 1.3992455894 0 0"
         qvel="0.360870017908 2.61700429848 0.0522976053117 -0.0522976053117 0" ctrl="0 0"/>
    <key name="stand" qpos="-0.00366371652724 0.657637116639 1.42371797141 0 0"
         qvel="0 0 0 0 0" ctrl="0 0"/>
  </keyframe>
</mujoco>
