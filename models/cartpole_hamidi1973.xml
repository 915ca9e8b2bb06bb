<!--
  cartpole_hamidi1973.xml: the cart-pendulum rig of document 001 (H. Hamidi-Hashemi, MS
  thesis, University of Houston, 1973, file 001_2b71566d0b29e135.txt), chapter VII.

  Plant, eqs (20)-(21): cart m1 with viscous friction K on a horizontal track, a bob m2 on a
  massless rod of length l; g = 32.174 ft/s^2 = 9.80665 m/s^2 (standard gravity).
  The thesis's US units, converted exactly (1 lbm = 0.45359237 kg, 1 in = 0.0254 m,
  1 ft = 0.3048 m, 1 lbf = 4.4482216152605 N):
    m1 = 2 lbm             = 0.90718474 kg          (cart: inertial mass below)
    m2 = 0.25 lbm          = 0.1133980925 kg        (bob: point mass)
    l  = 8 in              = 0.2032 m               (pivot to bob)
    K  = 0.013 lbf s/ft    = 0.18972073818 N s/m    (slide joint damping)
  The bob's rotational inertia about its centre is 1e-10 kg m^2 (MuJoCo needs a non-zero
  inertia on a moving body); against m2 l^2 = 4.68e-3 kg m^2 that is a 2e-8 relative change.

  Units: SI (m, kg, s, N, rad). Signs (invpend_mj.conventions): x along +x (the slide axis);
  theta = 0 upright, positive when the bob moves toward +x (hinge axis +y); the actuator
  force is positive along +x.

  Limits: actuator "force" ctrlrange +-10 N (2.25 lbf) with gear 1, so ctrl is the force in
  N; the thesis gives no number (its relay "limits the voltage across the motor"); 10 N is
  about 1.3 times the force its design asks for from 0.2 rad. Hinge range +-pi/2.

  Integrator RK4, timestep 1 ms, contacts off (no geom collides): see docs/models.md for why.
-->
<mujoco model="cartpole_hamidi1973">
  <compiler angle="radian" inertiafromgeom="false"/>
  <option timestep="0.001" integrator="RK4" gravity="0 0 -9.80665">
    <flag contact="disable"/>
  </option>

  <default>
    <geom contype="0" conaffinity="0"/>
    <default class="rod">
      <geom type="capsule" size="0.004" rgba="0.85 0.55 0.15 1"/>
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
    <light name="key" pos="0 -1.5 2" dir="0 0.6 -0.8"/>
    <geom name="floor" type="plane" size="4 1 0.5" material="grid"/>
    <geom name="rail" type="box" pos="0 0 0.01" size="4 0.01 0.01" rgba="0.6 0.6 0.6 1"/>
    <camera name="side" pos="0 -1.4 0.3" xyaxes="1 0 0 0 0.2 1"/>
    <body name="cart" pos="0 0 0.05">
      <inertial pos="0 0 0" mass="0.90718474" diaginertia="1e-3 1e-3 1e-3"/>
      <!-- damping: viscous friction K = 0.013 lbf s/ft in N s/m -->
      <joint name="slider" type="slide" axis="1 0 0" damping="0.1897207381836827"/>
      <geom name="cart" type="box" size="0.08 0.05 0.025" rgba="0.2 0.45 0.8 1"/>
      <camera name="follow" mode="track" pos="0 -1.0 0.2" xyaxes="1 0 0 0 0.2 1"/>
      <body name="pole" pos="0 0 0.025">
        <inertial pos="0 0 0.2032" mass="0.1133980925" diaginertia="1e-10 1e-10 1e-10"/>
        <joint name="hinge" type="hinge" axis="0 1 0" range="-1.5707963267948966 1.5707963267948966"/>
        <geom name="rod" class="rod" fromto="0 0 0 0 0 0.2032"/>
        <geom name="bob" type="sphere" pos="0 0 0.2032" size="0.02" rgba="0.8 0.2 0.2 1"/>
      </body>
    </body>
  </worldbody>

  <actuator>
    <!-- gear 1: ctrl is the force on the cart in N, positive along +x -->
    <motor name="force" joint="slider" gear="1" ctrlrange="-10 10"/>
  </actuator>

  <sensor>
    <jointpos name="x" joint="slider"/>
    <jointpos name="theta" joint="hinge"/>
    <jointvel name="x_dot" joint="slider"/>
    <jointvel name="theta_dot" joint="hinge"/>
  </sensor>
</mujoco>
