"""A 6-DoF arm with the UR5e's published kinematics and a parallel gripper.

Link offsets follow Universal Robots' UR5e parameters (d1 0.1625, a2 0.425,
a3 0.3922, d4 0.1333, d5 0.0997, d6 0.0996; the shoulder/elbow/wrist y offsets
0.138 - 0.131 + 0.127 add up to d4). Joint limits are +-2 pi except the elbow
(+-pi, as UR's own models restrict it to avoid self-collision). Torque limits
are the UR5e's (150 N m for the three big joints, 28 N m for the wrists). The
gripper is a 2F-85-like parallel jaw: 85 mm stroke, force-limited fingers.
"""

from __future__ import annotations

import math

from .mjcf_parts import ROBOT_CONTACT, VISUAL_ONLY

JOINTS = ("shoulder_pan", "shoulder_lift", "elbow", "wrist_1", "wrist_2", "wrist_3")
JOINT_LIMITS = ((-2 * math.pi, 2 * math.pi), (-2 * math.pi, 2 * math.pi), (-math.pi, math.pi),
                (-2 * math.pi, 2 * math.pi), (-2 * math.pi, 2 * math.pi), (-2 * math.pi, 2 * math.pi))
TORQUE_LIMITS = (150.0, 150.0, 150.0, 28.0, 28.0, 28.0)
#: Tool pointing down above the table, elbow up.
HOME_JOINTS = (0.0, -1.9, 1.9, -1.571, -1.571, 0.0)
FINGER_STROKE = 0.0425  # per finger; 85 mm between the pads when open
TCP_OFFSET = 0.145  # flange to the centre of the finger pads

_BLUE = "0.45 0.65 0.85 1"
_GREY = "0.78 0.8 0.82 1"
_DARK = "0.15 0.15 0.17 1"

_Q_Y90 = "0.70711 0 0.70711 0"


def arm_body(x: float = 0.0, y: float = 0.0, z: float = 0.0) -> str:
    """The arm's body tree, base at (x, y, z)."""
    k = 'gravcomp="1"'
    c = ROBOT_CONTACT
    return f"""
<body name="ur5e_base" pos="{x} {y} {z}">
  <geom type="cylinder" size="0.075 0.045" pos="0 0 0.045" rgba="{_GREY}" {VISUAL_ONLY}/>
  <body name="shoulder_link" pos="0 0 0.1625" {k}>
    <inertial pos="0 0 0" mass="3.761" diaginertia="0.0103 0.0103 0.0067"/>
    <joint name="shoulder_pan" axis="0 0 1" range="{JOINT_LIMITS[0][0]:.5f} {JOINT_LIMITS[0][1]:.5f}"/>
    <geom type="cylinder" size="0.062 0.07" pos="0 0 -0.02" rgba="{_BLUE}" {c}/>
    <body name="upper_arm_link" pos="0 0.138 0" quat="{_Q_Y90}" {k}>
      <inertial pos="0 0 0.2125" mass="8.058" diaginertia="0.1338 0.1338 0.0151"/>
      <joint name="shoulder_lift" axis="0 1 0" range="{JOINT_LIMITS[1][0]:.5f} {JOINT_LIMITS[1][1]:.5f}"/>
      <geom type="cylinder" size="0.062 0.07" quat="0.70711 0.70711 0 0" rgba="{_BLUE}" {c}/>
      <geom type="capsule" fromto="0 0 0.06 0 0 0.38" size="0.052" rgba="{_GREY}" {c}/>
      <body name="forearm_link" pos="0 -0.131 0.425" {k}>
        <inertial pos="0 0 0.196" mass="2.846" diaginertia="0.0312 0.0312 0.004"/>
        <joint name="elbow" axis="0 1 0" range="{JOINT_LIMITS[2][0]:.5f} {JOINT_LIMITS[2][1]:.5f}"/>
        <geom type="cylinder" size="0.052 0.06" quat="0.70711 0.70711 0 0" rgba="{_BLUE}" {c}/>
        <geom type="capsule" fromto="0 0 0.05 0 0 0.36" size="0.04" rgba="{_GREY}" {c}/>
        <body name="wrist_1_link" pos="0 0 0.3922" quat="{_Q_Y90}" {k}>
          <inertial pos="0 0.127 0" mass="1.37" diaginertia="0.0022 0.0022 0.0022"/>
          <joint name="wrist_1" axis="0 1 0" range="{JOINT_LIMITS[3][0]:.5f} {JOINT_LIMITS[3][1]:.5f}"/>
          <geom type="cylinder" size="0.04 0.05" pos="0 0.08 0" quat="0.70711 0.70711 0 0" rgba="{_BLUE}" {c}/>
          <body name="wrist_2_link" pos="0 0.127 0" {k}>
            <inertial pos="0 0 0.1" mass="1.3" diaginertia="0.0021 0.0021 0.0021"/>
            <joint name="wrist_2" axis="0 0 1" range="{JOINT_LIMITS[4][0]:.5f} {JOINT_LIMITS[4][1]:.5f}"/>
            <geom type="cylinder" size="0.04 0.045" pos="0 0 0.06" rgba="{_BLUE}" {c}/>
            <body name="wrist_3_link" pos="0 0 0.0997" {k}>
              <inertial pos="0 0.07 0" mass="0.365" diaginertia="0.0003 0.0003 0.0003"/>
              <joint name="wrist_3" axis="0 1 0" range="{JOINT_LIMITS[5][0]:.5f} {JOINT_LIMITS[5][1]:.5f}"/>
              <geom type="cylinder" size="0.04 0.035" pos="0 0.06 0" quat="0.70711 0.70711 0 0" rgba="{_GREY}" {c}/>
              <body name="flange" pos="0 0.0996 0" quat="0.70711 -0.70711 0 0" {k}>
                {gripper_body()}
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </body>
</body>"""


def gripper_body() -> str:
    """Palm, two slide fingers with friction pads, the TCP site and the wrist camera
    (flange frame: z is the approach direction, the fingers close along y)."""
    c = ROBOT_CONTACT
    pad = 'friction="1.6 0.02 0.001" condim="4" solref="0.004 1" solimp="0.95 0.99 0.001"'
    finger = []
    for side, sign in (("left", 1), ("right", -1)):
        finger.append(f"""
<body name="finger_{side}" gravcomp="1">
  <inertial pos="0 {sign * 0.01} 0.1" mass="0.05" diaginertia="1e-5 1e-5 1e-5"/>
  <joint name="finger_{side}" type="slide" axis="0 {sign} 0" range="0 {FINGER_STROKE}" damping="2" armature="0.01"/>
  <geom name="finger_{side}/link" type="box" size="0.011 0.005 0.04" pos="0 {sign * 0.009} 0.095" rgba="{_DARK}" {c}/>
  <geom name="finger_{side}/pad" type="box" size="0.011 0.004 0.02" pos="0 {sign * 0.004} {TCP_OFFSET}" rgba="0.3 0.3 0.3 1" {c} {pad}/>
</body>""")
    return f"""
<geom name="gripper/palm" type="box" size="0.03 0.055 0.025" pos="0 0 0.035" rgba="{_DARK}" {c}/>
<geom type="cylinder" size="0.038 0.006" pos="0 0 0.006" rgba="{_GREY}" {VISUAL_ONLY}/>
<site name="tcp" pos="0 0 {TCP_OFFSET}" size="0.004" rgba="1 0 0 0"/>
<camera name="wrist" pos="0.06 0 0.065" xyaxes="0 1 0 0.985 0 0.174" fovy="70"/>
{''.join(finger)}"""


def arm_actuators() -> str:
    rows = []
    for j, tau in zip(JOINTS, TORQUE_LIMITS):
        kp = 3000 if tau > 100 else 500
        kv = 250 if tau > 100 else 30
        rows.append(f'<position name="{j}" joint="{j}" kp="{kp}" kv="{kv}" forcerange="{-tau} {tau}" '
                    f'ctrlrange="{JOINT_LIMITS[JOINTS.index(j)][0]:.5f} {JOINT_LIMITS[JOINTS.index(j)][1]:.5f}"/>')
    for side in ("left", "right"):
        rows.append(f'<position name="finger_{side}" joint="finger_{side}" kp="4000" kv="40" forcerange="-60 60" '
                    f'ctrlrange="-0.01 {FINGER_STROKE}"/>')
    return "\n".join(rows)
