<!-- reward-sweeper's compact spatial arm: a right arm on a torso, 3 DoF, 10 muscles.
     Muscles act on fixed tendons: a tendon's length is a weighted sum of joint angles, the
     weights are the muscle's moment arms (m/rad). Negative weight = the muscle's pull turns the
     joint in its positive direction. Every muscle gets an explicit lengthrange. -->
<mujoco model="arm">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.005" integrator="implicitfast"/>
  <default>
    <joint damping="0.6" armature="0.02" limited="true"/>
    <geom contype="2" conaffinity="0" rgba="0.85 0.7 0.6 1"/>
    <muscle ctrllimited="true" ctrlrange="0 1"/>
  </default>
  <worldbody>
    <light pos="0.6 -0.6 2.6" dir="-0.3 0.3 -1"/>
    <geom name="floor" type="plane" size="2 2 0.1" pos="0 0 0" contype="0" conaffinity="0" rgba="0.9 0.9 0.9 1"/>
    <body name="torso" pos="0 0 1.0">
      <geom name="torso" type="box" size="0.1 0.17 0.3" pos="-0.02 0.17 0.1" contype="0" conaffinity="0" rgba="0.5 0.55 0.6 1"/>
      <geom name="head" type="sphere" size="0.1" pos="-0.02 0.17 0.55" contype="0" conaffinity="0" rgba="0.5 0.55 0.6 1"/>
      <body name="humerus" pos="0 -0.02 0.4">
        <joint name="shoulder_flex" axis="0 -1 0" range="-0.6 2.6"/>
        <joint name="shoulder_abd" axis="-1 0 0" range="-0.5 1.6"/>
        <geom name="upper_arm" type="capsule" fromto="0 0 0 0 0 -0.3" size="0.04" mass="2.0"/>
        <body name="forearm" pos="0 0 -0.3">
          <joint name="elbow_flex" axis="0 -1 0" range="0 2.5"/>
          <geom name="forearm" type="capsule" fromto="0 0 0 0 0 -0.26" size="0.03" mass="1.2"/>
          <geom name="hand" type="capsule" fromto="0 0 -0.27 0 0 -0.4" size="0.02" mass="0.4"/>
          <site name="fingertip" pos="0 0 -0.43" size="0.005"/>
        </body>
      </body>
    </body>
  </worldbody>
  <tendon>
    <fixed name="deltoid_anterior"><joint joint="shoulder_flex" coef="-0.025"/><joint joint="shoulder_abd" coef="-0.008"/></fixed>
    <fixed name="deltoid_lateral"><joint joint="shoulder_abd" coef="-0.025"/></fixed>
    <fixed name="deltoid_posterior"><joint joint="shoulder_flex" coef="0.022"/><joint joint="shoulder_abd" coef="-0.008"/></fixed>
    <fixed name="pectoralis"><joint joint="shoulder_flex" coef="-0.015"/><joint joint="shoulder_abd" coef="0.02"/></fixed>
    <fixed name="coracobrachialis"><joint joint="shoulder_flex" coef="-0.015"/><joint joint="shoulder_abd" coef="0.006"/></fixed>
    <fixed name="latissimus"><joint joint="shoulder_flex" coef="0.02"/><joint joint="shoulder_abd" coef="0.022"/></fixed>
    <fixed name="biceps"><joint joint="shoulder_flex" coef="-0.01"/><joint joint="elbow_flex" coef="-0.03"/></fixed>
    <fixed name="triceps_long"><joint joint="shoulder_flex" coef="0.01"/><joint joint="elbow_flex" coef="0.025"/></fixed>
    <fixed name="brachialis"><joint joint="elbow_flex" coef="-0.025"/></fixed>
    <fixed name="triceps_lateral"><joint joint="elbow_flex" coef="0.022"/></fixed>
  </tendon>
  <actuator>
    <muscle name="deltoid_anterior" tendon="deltoid_anterior" force="1000" lengthrange="-0.078 0.019"/>
    <muscle name="deltoid_lateral" tendon="deltoid_lateral" force="1100" lengthrange="-0.04 0.0125"/>
    <muscle name="deltoid_posterior" tendon="deltoid_posterior" force="700" lengthrange="-0.026 0.062"/>
    <muscle name="pectoralis" tendon="pectoralis" force="700" lengthrange="-0.049 0.041"/>
    <muscle name="coracobrachialis" tendon="coracobrachialis" force="300" lengthrange="-0.042 0.019"/>
    <muscle name="latissimus" tendon="latissimus" force="800" lengthrange="-0.023 0.088"/>
    <muscle name="biceps" tendon="biceps" force="600" lengthrange="-0.101 0.006"/>
    <muscle name="triceps_long" tendon="triceps_long" force="700" lengthrange="-0.006 0.089"/>
    <muscle name="brachialis" tendon="brachialis" force="800" lengthrange="-0.0625 0"/>
    <muscle name="triceps_lateral" tendon="triceps_lateral" force="700" lengthrange="0 0.055"/>
  </actuator>
  <keyframe>
    <key name="hanging" qpos="0 0 0"/>
  </keyframe>
</mujoco>
