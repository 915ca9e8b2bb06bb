<!--
  cartpole_katupitiya.xml: the cart-pendulum of document 002 (J. Katupitiya, "Modeling and
  Control of Mechatronic Systems", Exercise 2, file 002_48d7415e9a048277.txt).

  Plant, eqs (2.6)-(2.7): cart M = 2 kg on a frictionless horizontal track, a point mass
  m = 0.1 kg on a massless rod, l = 0.5 m from the pivot; g = 9.81 m/s^2 (Task 1 (a)).
  The bob's rotational inertia about its centre is 1e-10 kg m^2 (MuJoCo needs a non-zero
  inertia on a moving body); against m l^2 = 0.025 kg m^2 that is a 4e-9 relative change.

  Units: SI (m, kg, s, N, rad). Signs (invpend_mj.conventions): x along +x (the slide axis);
  theta = 0 upright, positive when the bob moves toward +x (hinge axis +y); the actuator
  force is positive along +x.

  Limits: actuator "force" ctrlrange +-100 N with gear 1, so ctrl is the force in N (the
  document gives no limit; 100 N is five times the largest force of its Task 2 design
  from 2 degrees). Hinge range +-pi/2: the rod lies on the cart deck.

  Integrator RK4, timestep 1 ms, contacts off (no geom collides): see docs/models.md for why.
-->
<mujoco model="cartpole_katupitiya">
  <compiler angle="radian" inertiafromgeom="false"/>
  <option timestep="0.001" integrator="RK4" gravity="0 0 -9.81">
    <flag contact="disable"/>
  </option>

  <default>
    <geom contype="0" conaffinity="0"/>
    <default class="rod">
      <geom type="capsule" size="0.01" rgba="0.85 0.55 0.15 1"/>
    </default>
  </default>

  <visual>
    <global offwidth="1280" offheight="720"/>
  </visual>

  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.25 0.27 0.30" rgb2="0.32 0.34 0.37"
             width="64" height="64"/>
    <material name="grid" texture="grid" texrepeat="8 8"/>
  </asset>

  <worldbody>
    <light name="key" pos="0 -3 4" dir="0 0.6 -0.8"/>
    <geom name="floor" type="plane" size="10 2 1" material="grid"/>
    <geom name="rail" type="box" pos="0 0 0.02" size="10 0.02 0.02" rgba="0.6 0.6 0.6 1"/>
    <camera name="side" pos="0 -3.5 0.8" xyaxes="1 0 0 0 0.2 1"/>
    <body name="cart" pos="0 0 0.1">
      <inertial pos="0 0 0" mass="2" diaginertia="0.01 0.01 0.01"/>
      <joint name="slider" type="slide" axis="1 0 0"/>
      <geom name="cart" type="box" size="0.15 0.1 0.05" rgba="0.2 0.45 0.8 1"/>
      <camera name="follow" mode="track" pos="0 -2.5 0.5" xyaxes="1 0 0 0 0.2 1"/>
      <body name="pole" pos="0 0 0.05">
        <inertial pos="0 0 0.5" mass="0.1" diaginertia="1e-10 1e-10 1e-10"/>
        <joint name="hinge" type="hinge" axis="0 1 0" range="-1.5707963267948966 1.5707963267948966"/>
        <geom name="rod" class="rod" fromto="0 0 0 0 0 0.5"/>
        <geom name="bob" type="sphere" pos="0 0 0.5" size="0.04" rgba="0.8 0.2 0.2 1"/>
      </body>
    </body>
  </worldbody>

  <actuator>
    <!-- gear 1: ctrl is the force on the cart in N, positive along +x -->
    <motor name="force" joint="slider" gear="1" ctrlrange="-100 100"/>
  </actuator>

  <sensor>
    <jointpos name="x" joint="slider"/>
    <jointpos name="theta" joint="hinge"/>
    <jointvel name="x_dot" joint="slider"/>
    <jointvel name="theta_dot" joint="hinge"/>
  </sensor>
</mujoco>
