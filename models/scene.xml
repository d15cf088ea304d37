<!-- The world of the SLOM hopper: the robot (slom.xml), the ground the engine moves to each
     landing height, a light, a side camera and the offscreen framebuffer.
     python -m slom_mj.view --model opens this file in MuJoCo's viewer at its keyframe
     "gait" (python -m mujoco.viewer --mjcf models/scene.xml opens it too: load a keyframe
     there, qpos0 being the coordinates' origin).  Stepped from "gait" by plain MuJoCo, the
     hopper flies as the engines' flight phase 1 does (the latch holds the leg at its stop);
     nothing retracts the leg or controls the wheel, so it lands stiff-legged and falls over
     (the gait is unstable, |lambda_1| = 4.8).  It lands on the floor: the torso's and the
     leg's hulls collide with the ground here (the engines switch them off: in the thesis
     only the foot touches the ground).  python -m slom_mj.view without --model replays a
     controlled run instead. -->
<mujoco model="slom scene">
  <include file="slom.xml"/>

  <!-- the viewer's framing: the hopper over a hop (about 1.4 m tall at its apex) rather than
       the 100 m terrain box, seen from the side -->
  <statistic center="0.15 0 0.7" extent="1.3" meansize="0.05"/>

  <visual>
    <global offwidth="1280" offheight="960" azimuth="90" elevation="-8"/>
    <headlight ambient="0.35 0.35 0.35" diffuse="0.6 0.6 0.6"/>
    <quality shadowsize="2048"/>
  </visual>

  <asset>
    <texture name="sky" type="skybox" builtin="gradient" rgb1="0.75 0.85 0.95" rgb2="0.35 0.45 0.6"
             width="256" height="256"/>
    <!-- a 0.25 m checker whatever the box's size (texuniform: texrepeat counts per metre) -->
    <texture name="grid" type="2d" builtin="checker" rgb1="0.62 0.64 0.66" rgb2="0.48 0.50 0.53"
             width="512" height="512"/>
    <material name="grid" texture="grid" texrepeat="2 2" texuniform="true" reflectance="0.02"/>
  </asset>

  <worldbody>
    <light name="sun" pos="0 -2 4" dir="0 0.5 -1" directional="true"/>
    <!-- The ground under the foot: its top face is moved to each landing height by the
         engine (the step disturbances of section 3.1.2); visual-only copies show the steps.
         Here its top stands 10 um below the foot's sphere at the keyframes: MuJoCo engages a
         contact within the foot's margin (1 um), and a ground touching the foot as the gait
         keyframe leaves it would grip it in the first step (the engines keep the contact off
         through the take-off). -->
    <geom name="terrain" class="collision" type="box" size="50 1 0.5" pos="0 0 -0.50011"
          material="grid" group="0" friction="2 0.005 0.0001" conaffinity="3"/>
    <camera name="side" pos="0.15 -3.2 0.7" xyaxes="1 0 0 0 0 1" mode="fixed"/>

  </worldbody>
</mujoco>
