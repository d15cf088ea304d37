<!-- The world of the SLOM hopper: the robot (slom.xml), the ground the engine moves to each
     landing height, a light, a side camera and the offscreen framebuffer.
     python -m mujoco.viewer --mjcf models/scene.xml opens on the hopper at its fixed point
     (load the keyframe "fixed_point": standing on its foot at the standard position, the
     leg about to reach its stop), framed by the statistic below.  Stepped from there by
     plain MuJoCo it takes off, and then falls over within a second: nothing controls it
     (the gait is unstable, |lambda_1| = 4.8, and no latch holds the leg in flight).  It
     lands on the floor: the torso's and the leg's hulls collide with the ground here (the
     engines switch them off: in the thesis only the foot touches the ground).
     python -m slom_mj.view replays a controlled run instead. -->
<mujoco model="slom scene">
  <include file="slom.xml"/>

  <!-- the viewer's framing: the hopper (1 m tall) rather than the 100 m terrain box -->
  <statistic center="0.3 0 0.45" extent="1.6" meansize="0.05"/>

  <visual>
    <global offwidth="1280" offheight="960"/>
    <headlight ambient="0.35 0.35 0.35" diffuse="0.6 0.6 0.6"/>
    <quality shadowsize="2048"/>
  </visual>

  <asset>
    <texture name="sky" type="skybox" builtin="gradient" rgb1="0.75 0.85 0.95" rgb2="0.35 0.45 0.6"
             width="256" height="256"/>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.82 0.84 0.86" rgb2="0.72 0.74 0.77"
             width="512" height="512"/>
    <material name="grid" texture="grid" texrepeat="8 8" reflectance="0.05"/>
  </asset>

  <worldbody>
    <light name="sun" pos="0 -2 4" dir="0 0.5 -1" directional="true"/>
    <!-- The ground under the foot: its top face is moved to each landing height by the
         engine (the step disturbances of section 3.1.2); visual-only copies show the steps. -->
    <geom name="terrain" class="collision" type="box" size="50 1 0.5" pos="0 0 -0.5"
          material="grid" group="0" friction="2 0.005 0.0001" conaffinity="3"/>
    <camera name="side" pos="0 -3 0.6" xyaxes="1 0 0 0 0 1" mode="fixed"/>

  </worldbody>
</mujoco>
