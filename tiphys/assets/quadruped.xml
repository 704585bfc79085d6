<mujoco model="quadruped">
  <!-- A 15-body, 22-hinge capsule quadruped with position servos on every joint: the engine
       benchmark model (and the demo). x forward, y left, z up. -->
  <compiler angle="degree"/>
  <option timestep="0.002" gravity="0 0 -9.81"/>
  <default>
    <geom type="capsule" density="970" friction="1.0" contype="1" conaffinity="0"/>
    <joint type="hinge" damping="0.05" armature="0.002"/>
    <position kp="12" kv="0.3" forcerange="-8 8"/>
  </default>
  <worldbody>
    <geom name="floor" type="plane" size="10 10 0.1" contype="1" conaffinity="1"/>
    <body name="torso_front" pos="0 0 0.277">
      <freejoint name="root"/>
      <geom fromto="0 0 0 0.13 0 0" size="0.06"/>
      <body name="head" pos="0.15 0 0.03">
        <joint name="neck_x" axis="1 0 0" range="-5 5"/>
        <joint name="neck_y" axis="0 1 0" range="-50 50"/>
        <joint name="neck_z" axis="0 0 1" range="-30 30"/>
        <geom fromto="0 0 0 0.05 0 0.05" size="0.03"/>
        <geom type="ellipsoid" pos="0.09 0 0.07" size="0.06 0.04 0.04"/>
      </body>
      <body name="torso_rear" pos="-0.03 0 0">
        <joint name="torso_x" axis="1 0 0" range="-45 45"/>
        <joint name="torso_y" axis="0 1 0" range="-45 45"/>
        <joint name="torso_z" axis="0 0 1" range="-45 45"/>
        <geom fromto="0 0 0 -0.15 0 0" size="0.055"/>
      <body name="rl_upper" pos="-0.14 0.055 -0.03">
        <joint name="rl_root_x" axis="1 0 0" range="-30 30"/>
        <joint name="rl_root_y" axis="0 1 0" range="-60 60"/>
        <geom fromto="0 0 0 0 0 -0.10" size="0.022"/>
        <body name="rl_lower" pos="0 0 -0.10">
          <joint name="rl_knee" axis="0 1 0" range="-100 100"/>
          <geom fromto="0 0 0 0 0 -0.09" size="0.018"/>
          <body name="rl_foot" pos="0 0 -0.09">
            <joint name="rl_ankle" axis="0 1 0" range="-60 60"/>
            <geom fromto="0 0 0 0.03 0 -0.04" size="0.016"/>
          </body>
        </body>
      </body>
      <body name="rr_upper" pos="-0.14 -0.055 -0.03">
        <joint name="rr_root_x" axis="1 0 0" range="-30 30"/>
        <joint name="rr_root_y" axis="0 1 0" range="-60 60"/>
        <geom fromto="0 0 0 0 0 -0.10" size="0.022"/>
        <body name="rr_lower" pos="0 0 -0.10">
          <joint name="rr_knee" axis="0 1 0" range="-100 100"/>
          <geom fromto="0 0 0 0 0 -0.09" size="0.018"/>
          <body name="rr_foot" pos="0 0 -0.09">
            <joint name="rr_ankle" axis="0 1 0" range="-60 60"/>
            <geom fromto="0 0 0 0.03 0 -0.04" size="0.016"/>
          </body>
        </body>
      </body>
      </body>
      <body name="fl_upper" pos="0.11 0.055 -0.03">
        <joint name="fl_root_x" axis="1 0 0" range="-30 30"/>
        <joint name="fl_root_y" axis="0 1 0" range="-60 60"/>
        <geom fromto="0 0 0 0 0 -0.10" size="0.022"/>
        <body name="fl_lower" pos="0 0 -0.10">
          <joint name="fl_knee" axis="0 1 0" range="-100 100"/>
          <geom fromto="0 0 0 0 0 -0.09" size="0.018"/>
          <body name="fl_foot" pos="0 0 -0.09">
            <joint name="fl_ankle" axis="0 1 0" range="-60 60"/>
            <geom fromto="0 0 0 0.03 0 -0.04" size="0.016"/>
          </body>
        </body>
      </body>
      <body name="fr_upper" pos="0.11 -0.055 -0.03">
        <joint name="fr_root_x" axis="1 0 0" range="-30 30"/>
        <joint name="fr_root_y" axis="0 1 0" range="-60 60"/>
        <geom fromto="0 0 0 0 0 -0.10" size="0.022"/>
        <body name="fr_lower" pos="0 0 -0.10">
          <joint name="fr_knee" axis="0 1 0" range="-100 100"/>
          <geom fromto="0 0 0 0 0 -0.09" size="0.018"/>
          <body name="fr_foot" pos="0 0 -0.09">
            <joint name="fr_ankle" axis="0 1 0" range="-60 60"/>
            <geom fromto="0 0 0 0.03 0 -0.04" size="0.016"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <position name="neck_x" joint="neck_x"/>
    <position name="neck_y" joint="neck_y"/>
    <position name="neck_z" joint="neck_z"/>
    <position name="torso_x" joint="torso_x"/>
    <position name="torso_y" joint="torso_y"/>
    <position name="torso_z" joint="torso_z"/>
    <position name="rl_root_x" joint="rl_root_x"/>
    <position name="rl_root_y" joint="rl_root_y"/>
    <position name="rl_knee" joint="rl_knee"/>
    <position name="rl_ankle" joint="rl_ankle"/>
    <position name="rr_root_x" joint="rr_root_x"/>
    <position name="rr_root_y" joint="rr_root_y"/>
    <position name="rr_knee" joint="rr_knee"/>
    <position name="rr_ankle" joint="rr_ankle"/>
    <position name="fl_root_x" joint="fl_root_x"/>
    <position name="fl_root_y" joint="fl_root_y"/>
    <position name="fl_knee" joint="fl_knee"/>
    <position name="fl_ankle" joint="fl_ankle"/>
    <position name="fr_root_x" joint="fr_root_x"/>
    <position name="fr_root_y" joint="fr_root_y"/>
    <position name="fr_knee" joint="fr_knee"/>
    <position name="fr_ankle" joint="fr_ankle"/>
  </actuator>
</mujoco>
