<!--
  vectored_nozzle_aircraft.xml: document 000's plant as that paper models it (T. Lazar,
  P. Pastor, "Mathematical model of inverted pendulum with aircraft properties", file
  000_d482e6076fd8546b.txt): a hovering aircraft balanced on its thrust-vectored nozzle,
  treated as an inverted pendulum on a cart of negligible mass, eqs (5)-(6) with b = 0.

  Airframe ("airframe" body, "hinge" joint at the pivot): m = 15180 kg, I = 4.2138e5 kg m^2
  about its CG, CG l = 5.4 m above the pivot (section 1). The pivot rides on a carriage
  ("carriage" body, "slider" joint) that slides freely (b = 0); MuJoCo needs a non-zero mass
  on every moving body, so the carriage weighs 1e-6 kg and the nozzle 1e-9 kg: 7e-11 of the
  airframe's mass, far below any tolerance used here (the analytic model of eq (13) with
  M = 0 exactly lives in invpend_mj.analytic).

  Nozzle ("nozzle" body and hinge joint, on the carriage at the pivot): angle phi, positive
  when it pushes toward +x. Its deflection is limited to +-20 deg (joint range and the
  setpoint ctrlrange, 0.3490658503988659 rad). The actuator "nozzle" is MuJoCo's native pid
  element: its setpoint (ctrl, rad) is clamped to ctrlrange and moved at most slewmax =
  60 deg/s = 1.0471975511965976 rad/s (held in act: the engine-side rate limit). The servo
  force kp (act - phi) - kv dphi/dt on the nozzle's own inertia J (joint armature, 1 kg m^2;
  the paper gives none, and the servo's transfer function does not depend on it) realises
  phi/act = (kp/J) / (s^2 + (kv/J) s + kp/J) = 400 / (s^2 + 40 s + 400) (section 1, from
  its ref [1]) with kp = 400 N m/rad and kv = 40 N m s/rad.
  invpend_mj.bundled offers two switches by MjSpec edit: nozzle="ideal" (the paper's
  "nozzle dynamic replaced by step function": phi follows the rate-limited setpoint within
  one step) and rate_limiter="plugin" (the mujoco.pid plugin in place of the native element).

  Thrust: actuator "thrust" on site "thrust" at the pivot, along the nozzle axis (gear
  0 0 1 0 0 0: ctrl is the thrust in N). The keyframe "hover" sets it to 148916 N
  (section 4), so the lateral force on the carriage is T sin(phi), at most 50932 N at 20 deg.

  Units: SI (m, kg, s, N, rad). Signs (invpend_mj.conventions): x along +x; theta = 0
  upright, positive when the CG moves toward +x (hinge axis +y); phi positive toward +x.

  Integrator implicitfast (the servo's kv is integrated implicitly), timestep 1 ms: see
  README "Models" for why.
-->
<mujoco model="vectored_nozzle_aircraft">
  <compiler angle="radian" inertiafromgeom="false"/>
  <option timestep="0.001" integrator="implicitfast" gravity="0 0 -9.81"/>

  <default>
    <geom contype="0" conaffinity="0"/>
    <default class="airframe">
      <geom rgba="0.55 0.6 0.65 1"/>
    </default>
  </default>

  <visual>
    <global offwidth="1280" offheight="720"/>
    <map znear="0.05" zfar="500"/>
  </visual>

  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.25 0.27 0.30" rgb2="0.32 0.34 0.37"
             width="64" height="64"/>
    <material name="grid" texture="grid" texrepeat="40 10"/>
  </asset>

  <worldbody>
    <light name="key" pos="0 -30 40" dir="0 0.6 -0.8"/>
    <geom name="floor" type="plane" size="200 50 10" material="grid"/>
    <geom name="rail" type="box" pos="0 0 5.5" size="200 0.15 0.15" rgba="0.6 0.6 0.6 1"/>
    <camera name="side" pos="0 -48 13" xyaxes="1 0 0 0 0 1"/>
    <body name="carriage" pos="0 0 6">
      <inertial pos="0 0 0" mass="1e-6" diaginertia="1e-9 1e-9 1e-9"/>
      <joint name="slider" type="slide" axis="1 0 0"/>
      <geom name="carriage" type="box" size="0.8 0.6 0.3" rgba="0.2 0.45 0.8 1"/>
      <camera name="follow" mode="track" pos="0 -42 7" xyaxes="1 0 0 0 0 1"/>
      <body name="nozzle">
        <inertial pos="0 0 0" mass="1e-9" diaginertia="1e-12 1e-12 1e-12"/>
        <joint name="nozzle" type="hinge" axis="0 1 0" armature="1"
               range="-0.3490658503988659 0.3490658503988659"/>
        <geom name="nozzle" type="cylinder" fromto="0 0 0 0 0 -1.2" size="0.5" rgba="0.3 0.3 0.3 1"/>
        <geom name="plume" type="capsule" fromto="0 0 -1.3 0 0 -4" size="0.3" rgba="1 0.55 0.1 0.6"/>
        <site name="thrust" pos="0 0 0"/>
      </body>
      <body name="airframe">
        <inertial pos="0 0 5.4" mass="15180" diaginertia="4.2138e5 4.2138e5 4.2138e5"/>
        <joint name="hinge" type="hinge" axis="0 1 0" range="-1.5707963267948966 1.5707963267948966"/>
        <geom name="fuselage" class="airframe" type="capsule" fromto="0 0 0.6 0 0 15" size="0.9"/>
        <geom name="wing" class="airframe" type="box" pos="0 0 6" size="0.25 5.8 1.8"/>
        <geom name="cg" type="sphere" pos="0 0 5.4" size="0.35" rgba="0.9 0.9 0.2 1"/>
      </body>
    </body>
  </worldbody>

  <actuator>
    <!-- ctrl: nozzle angle setpoint in rad, clamped to +-20 deg, slewed at <= 60 deg/s -->
    <pid name="nozzle" joint="nozzle" input="pos" kp="400" kv="40" slewmax="1.0471975511965976"
         ctrlrange="-0.3490658503988659 0.3490658503988659"/>
    <!-- ctrl: thrust in N along the nozzle axis (gear: unit force along the site's z) -->
    <motor name="thrust" site="thrust" gear="0 0 1 0 0 0" ctrlrange="0 148916"/>
  </actuator>

  <sensor>
    <jointpos name="x" joint="slider"/>
    <jointpos name="theta" joint="hinge"/>
    <jointpos name="phi" joint="nozzle"/>
    <jointvel name="x_dot" joint="slider"/>
    <jointvel name="theta_dot" joint="hinge"/>
    <jointvel name="phi_dot" joint="nozzle"/>
  </sensor>

  <keyframe>
    <key name="hover" ctrl="0 148916"/>
  </keyframe>
</mujoco>
