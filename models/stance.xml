<!-- The SLOM hopper in stance with its foot pinned to the ground (the thesis's no-slip
     stance, section 2.2.2): the leg turns about the foot tip, the body slides along the leg
     on the spring, the rotor spins on the body.  Three generalized coordinates and no
     constraint to soften, so MuJoCo integrates the stance exactly as its RK4 does.  Every
     physical number is Table 2.1 / 4.2 and is written from slom_mj.params.Params (as for
     slom.xml); the engine places the world frame at the touchdown point.  See models/README.md. -->
<mujoco model="slom stance">
  <compiler angle="radian" autolimits="true" inertiafromgeom="false"/>
  <option timestep="0.001" integrator="RK4" gravity="0 0 -9.81">
    <flag contact="disable" constraint="disable"/>
  </option>

  <worldbody>
    <!-- the leg, its frame at the foot tip, x along the leg (foot to D): theta = the hinge angle -->
    <body name="leg" pos="0 0 0">
      <joint name="theta" type="hinge" axis="0 -1 0"/>
      <inertial pos="0.25 0 0" mass="0.3" diaginertia="0.008 0.008 0.008"/>
      <!-- the body: its CG at (l, d) in the leg's frame; the slide is l - L_to, the spring
           K_s with springref = delta, so its force is -K_s (l - L_0) -->
      <body name="torso" pos="0.65 0 0.1">
        <joint name="leg" type="slide" axis="1 0 0" stiffness="2000" springref="0.002"/>
        <inertial pos="0 0 0" mass="2.5" diaginertia="0.8 0.8 0.8"/>
        <body name="rotor" pos="0 0 0">
          <joint name="rotor" type="hinge" axis="0 -1 0"/>
          <inertial pos="0 0 0" mass="0.5" diaginertia="0.005 0.005 0.005"/>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
