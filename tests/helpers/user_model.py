"""A user model as researchers write them: default classes (and a childclass), sensors of its
own, and actuators that are not muscles (a motor between the muscles, a filtered servo)."""

from pathlib import Path

USER_ARM = """\
<mujoco model="lab_arm">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.005"/>
  <default>
    <default class="arm">
      <joint damping="0.5" armature="0.02" limited="true"/>
      <geom type="capsule" contype="2" conaffinity="0" rgba="0.8 0.7 0.6 1"/>
      <default class="flexor">
        <muscle ctrlrange="0 1" force="900"/>
      </default>
      <default class="extensor">
        <muscle ctrlrange="0 1" force="700"/>
      </default>
    </default>
  </default>
  <worldbody>
    <body name="chest" pos="0 0 1.0">
      <geom name="chest" type="box" size="0.1 0.17 0.3" pos="-0.02 0.17 0.1" contype="0"/>
      <body name="upper" pos="0 -0.02 0.4" childclass="arm">
        <joint name="flex" axis="0 -1 0" range="-0.6 2.6"/>
        <joint name="abduct" axis="-1 0 0" range="-0.5 1.6"/>
        <geom name="upper" fromto="0 0 0 0 0 -0.3" size="0.04" mass="2"/>
        <site name="upper_imu" pos="0 0 -0.15"/>
        <body name="lower" pos="0 0 -0.3">
          <joint name="elbow" axis="0 -1 0" range="0 2.5"/>
          <geom name="lower" fromto="0 0 0 0 0 -0.4" size="0.03" mass="1.5"/>
          <site name="index_tip" pos="0 0 -0.43" size="0.005"/>
        </body>
      </body>
    </body>
  </worldbody>
  <tendon>
    <fixed name="front" class="arm"><joint joint="flex" coef="-0.025"/></fixed>
    <fixed name="back" class="arm"><joint joint="flex" coef="0.022"/></fixed>
    <fixed name="side" class="arm"><joint joint="abduct" coef="-0.025"/></fixed>
    <fixed name="inner" class="arm"><joint joint="abduct" coef="0.02"/></fixed>
    <fixed name="biceps" class="arm"><joint joint="elbow" coef="-0.03"/></fixed>
    <fixed name="triceps" class="arm"><joint joint="elbow" coef="0.025"/></fixed>
  </tendon>
  <actuator>
    <muscle name="front" class="flexor" tendon="front" lengthrange="-0.078 0.019"/>
    <muscle name="back" class="extensor" tendon="back" lengthrange="-0.026 0.062"/>
    <motor name="exo_abduct" joint="abduct" gear="5" ctrlrange="-1 1"/>
    <muscle name="side" class="flexor" tendon="side" lengthrange="-0.04 0.0125"/>
    <muscle name="inner" class="extensor" tendon="inner" lengthrange="-0.035 0.04"/>
    <muscle name="biceps" class="flexor" tendon="biceps" lengthrange="-0.101 0.006"/>
    <muscle name="triceps" class="extensor" tendon="triceps" lengthrange="-0.006 0.089"/>
    <general name="exo_elbow" joint="elbow" dyntype="filter" dynprm="0.05" gainprm="3"
             ctrlrange="-1 1"/>
  </actuator>
  <sensor>
    <jointpos name="elbow_angle" joint="elbow"/>
    <framepos name="tip_position" objtype="site" objname="index_tip"/>
    <accelerometer name="upper_imu" site="upper_imu"/>
    <actuatorfrc name="biceps_force" actuator="biceps"/>
  </sensor>
</mujoco>
"""
MUSCLES = 6
USER_MODEL = {"end_effector": "index_tip", "midline_y": 0.17}


def write_user_model(folder: Path) -> dict:
    """The model's file in `folder`, and the `model:` mapping of a sweep that uses it."""
    path = Path(folder) / "lab_arm.xml"
    path.write_text(USER_ARM)
    return {"xml": str(path), **USER_MODEL}
