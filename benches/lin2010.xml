<mujoco model="lin2010">
  <option timestep="0.001" integrator="RK4" gravity="0 0 -9.8" density="1025.0" viscosity="0.00121975"/>
  <compiler angle="radian" inertiafromgeom="false"/>
  <worldbody>
    <body name="shoulder" pos="0 0 0" quat="1 0 0 0">
      <joint name="shoulder" type="hinge" axis="0 0 1" pos="0 0 0"/>
      <inertial pos="0.24 0 0" mass="2.74" fullinertia="0.008 0.017 0.022 -0.003 0 0"/>
      <geom type="cylinder" fromto="0 0 0 0.24 0 0" size="0.045" fluidshape="ellipsoid" contype="0" conaffinity="0"/>
      <geom type="cylinder" fromto="0.24 0 0 0.24 -0.11 0" size="0.045" fluidshape="ellipsoid" contype="0" conaffinity="0"/>
      <body name="elbow" pos="0.24 -0.11 0" quat="0.7071067812 0.7071067812 0 0">
        <joint name="elbow" type="hinge" axis="0 0 1" pos="0 0 -0.11"/>
        <inertial pos="0 -0.1 0" mass="0.66" fullinertia="0.001 0.0003 0.001 0 0 0"/>
        <geom type="cylinder" fromto="0 0 0 0 -0.19 0" size="0.03" fluidshape="ellipsoid" contype="0" conaffinity="0"/>
        <body name="wrist" pos="0 -0.19 0" quat="0.7071067812 0.7071067812 0 0">
          <joint name="wrist" type="hinge" axis="0 0 1" pos="0 0 -0.19"/>
          <inertial pos="0 0 0.13" mass="0.7" fullinertia="0.004 0.004 0.0004 0 0 0"/>
          <geom type="cylinder" fromto="0 0 0 0 0 0.21" size="0.025" fluidshape="ellipsoid" contype="0" conaffinity="0"/>
          <body name="payload" pos="0 0 0.21" quat="1 0 0 0">
            <inertial pos="0 0 0" mass="5.0" diaginertia="1e-9 1e-9 1e-9"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="ff_shoulder" joint="shoulder" gear="1"/>
    <motor name="ff_elbow" joint="elbow" gear="1"/>
    <motor name="ff_wrist" joint="wrist" gear="1"/>
    <position name="p_shoulder" joint="shoulder" kp="2018.637357"/>
    <position name="p_elbow" joint="elbow" kp="916.1358935"/>
    <position name="p_wrist" joint="wrist" kp="0.394784176"/>
    <velocity name="d_shoulder" joint="shoulder" kv="128.5104455"/>
    <velocity name="d_elbow" joint="elbow" kv="58.3230224"/>
    <velocity name="d_wrist" joint="wrist" kv="0.02513274123"/>
  </actuator>
</mujoco>
