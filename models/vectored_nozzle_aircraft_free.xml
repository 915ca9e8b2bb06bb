<!--
  vectored_nozzle_aircraft_free.xml: the airframe, nozzle and thrust of document 000
  (file 000_d482e6076fd8546b.txt, section 1) flying free in the vertical x-z plane, for the
  paper's Figure 1 ("time responses of the inverted pendulum and thrust vectored aircraft").

  Airframe ("airframe" body, frame at its CG): m = 15180 kg, I = 4.2138e5 kg m^2 about the
  CG; planar joints "x" (slide +x), "z" (slide +z) and "pitch" (hinge +y through the CG).
  Nozzle ("nozzle" body and hinge, fixed to the airframe l = 5.4 m below the CG along the
  body axis; 1e-9 kg): the same pid servo, +-20 deg limits and 60 deg/s slew as in
  vectored_nozzle_aircraft.xml; phi is measured from the body axis.
  Thrust: actuator "thrust" along the nozzle axis, ctrl in N; the keyframe "hover" sets
  T = 148916 N = m g, so the airframe hovers.

  At hover the thrust passes through the CG whatever the pitch: the only pitch moment is
  -l T sin(phi), so the linearised pitch is a double integrator (poles at 0), not the
  pendulum's s^2 - 1.90836 of eq (22). invpend validate reports both.

  Units: SI (m, kg, s, N, rad). Signs: pitch positive when the nose (body +z) tilts toward
  +x, i.e. the CG moves toward +x of the nozzle, as theta of the pendulum; phi positive when
  the nozzle pushes toward +x of the body.

  Integrator implicitfast, timestep 1 ms, as the pendulum model.
-->
<mujoco model="vectored_nozzle_aircraft_free">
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
    <camera name="side" pos="0 -48 12" xyaxes="1 0 0 0 0 1"/>
    <body name="airframe" pos="0 0 11.4">
      <inertial pos="0 0 0" mass="15180" diaginertia="4.2138e5 4.2138e5 4.2138e5"/>
      <joint name="x" type="slide" axis="1 0 0"/>
      <joint name="z" type="slide" axis="0 0 1"/>
      <joint name="pitch" type="hinge" axis="0 1 0"/>
      <geom name="fuselage" class="airframe" type="capsule" fromto="0 0 -4.8 0 0 9.6" size="0.9"/>
      <geom name="wing" class="airframe" type="box" pos="0 0 0.6" size="0.25 5.8 1.8"/>
      <geom name="cg" type="sphere" size="0.35" rgba="0.9 0.9 0.2 1"/>
      <camera name="follow" mode="track" pos="0 -42 1" xyaxes="1 0 0 0 0 1"/>
      <body name="nozzle" pos="0 0 -5.4">
        <inertial pos="0 0 0" mass="1e-9" diaginertia="1e-12 1e-12 1e-12"/>
        <joint name="nozzle" type="hinge" axis="0 1 0" armature="1"
               range="-0.3490658503988659 0.3490658503988659"/>
        <geom name="nozzle" type="cylinder" fromto="0 0 0 0 0 -1.2" size="0.5" rgba="0.3 0.3 0.3 1"/>
        <geom name="plume" type="capsule" fromto="0 0 -1.3 0 0 -4" size="0.3" rgba="1 0.55 0.1 0.6"/>
        <site name="thrust" pos="0 0 0"/>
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
    <jointpos name="x" joint="x"/>
    <jointpos name="z" joint="z"/>
    <jointpos name="pitch" joint="pitch"/>
    <jointpos name="phi" joint="nozzle"/>
  </sensor>

  <keyframe>
    <key name="hover" ctrl="0 148916"/>
  </keyframe>
</mujoco>
