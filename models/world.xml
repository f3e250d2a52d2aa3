<!--
  The room around the wiping cell: floor, lights, sky. The robot base is at the world origin on a
  0.40 m pedestal (the floor is at z = -0.40); wiping.scene.builder attaches the robot, the tool and the
  table to this.
-->
<mujoco model="wiping_world">
  <compiler angle="radian" autolimits="true"/>
  <option integrator="implicitfast" timestep="0.001"/>
  <statistic center="0.45 0 0.45" extent="1.1"/>
  <visual>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>
    <rgba haze="0.15 0.25 0.35 1"/>
    <global azimuth="140" elevation="-25" offwidth="1280" offheight="720"/>
  </visual>
  <asset>
    <texture name="world_sky" type="skybox" builtin="gradient" rgb1="0.3 0.5 0.7" rgb2="0 0 0"
             width="512" height="3072"/>
    <texture name="world_floor" type="2d" builtin="checker" mark="edge" rgb1="0.2 0.3 0.4"
             rgb2="0.1 0.2 0.3" markrgb="0.8 0.8 0.8" width="300" height="300"/>
    <material name="world_floor" texture="world_floor" texuniform="true" texrepeat="5 5" reflectance="0.2"/>
    <material name="world_pedestal" rgba="0.3 0.32 0.35 1"/>
  </asset>
  <worldbody>
    <light name="world_key" pos="0.5 -0.8 2.5" dir="-0.2 0.3 -1" directional="true"/>
    <geom name="floor" type="plane" pos="0 0 -0.4" size="0 0 0.05" material="world_floor"
          contype="0" conaffinity="1"/>
    <geom name="pedestal" type="box" pos="-0.05 0 -0.2" size="0.17 0.17 0.2" material="world_pedestal"
          group="2" contype="0" conaffinity="0"/>
  </worldbody>
</mujoco>
