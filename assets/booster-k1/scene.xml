<!-- The league's world around the unchanged rcsssmj 0.2.1 robot.xml: the physics options and the pitch of
     rcsssmj/resources/environments/soccer/world.xml (timestep 5 ms, air density 1.2 kg/m^3, viscosity 2e-5 Pa s;
     the pitch a plane with default contact parameters; the robot's collision geoms have priority 1, so theirs are
     the contact's). The ball, goals and field markers that the server adds are left out: a robot beamed 2 m from
     the ball and far from the goals never touches them. See README.md. -->
<mujoco model="booster-k1">
  <include file="robot.xml"/>

  <option timestep="0.005" density="1.2" viscosity="0.00002"/>

  <worldbody>
    <light name="sun" directional="true" pos="0 0 1.3" dir="0 0 -1.3" diffuse="1 1 1" specular=".1 .1 .1"/>
    <geom name="pitch" type="plane" pos="0 0 0" size="27.5 18 20" rgba="0.2 0.6 0.2 1"/>
  </worldbody>
</mujoco>
