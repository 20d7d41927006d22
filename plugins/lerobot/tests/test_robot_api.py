"""Both directions with LeRobot's Robot API, each checked by a contract:

- an OmniAct arm (the sim UR5e, gripper and cameras) as a ``lerobot.robots.Robot``
  (LeRobot's interface: features, connect, observation, action, errors);
- ``lerobot.arm`` / ``lerobot.gripper`` HAL drivers over a LeRobot robot, run
  through the core HAL contract suites. The robot they wrap is that same
  OmniActRobot (a real lerobot Robot subclass over a real MuJoCo arm), the only
  LeRobot robot that can exist on a machine with no motors attached.
"""

from __future__ import annotations

from typing import Any, Callable, Iterator

import pytest

from omniact_sdk.testing.hal_contract import ArmContract, GripperContract

pytestmark = pytest.mark.sim


@pytest.fixture
def sim_robot(lerobot: Any, tmp_path: Any) -> Iterator[Callable[..., Any]]:
    from omniact_lerobot.robot import robot_classes

    config_cls, robot_cls = robot_classes()
    made: list[Any] = []

    def make(**kw: Any) -> Any:
        from lerobot.robots.utils import make_robot_from_config

        robot = make_robot_from_config(config_cls(calibration_dir=tmp_path, **kw))
        made.append(robot)
        return robot

    yield make
    for r in made:
        if r.is_connected:
            r.disconnect()
        r.close()


def test_sim_arm_is_a_lerobot_robot(sim_robot: Callable[..., Any]) -> None:
    from lerobot.datasets.utils import build_dataset_frame, hw_to_dataset_features
    from lerobot.robots.robot import Robot
    from lerobot.utils.errors import DeviceAlreadyConnectedError, DeviceNotConnectedError

    robot = sim_robot(scene_cameras=("front",), height=32, width=40, realtime_factor=None)
    assert isinstance(robot, Robot) and robot.config.type == "omniact"
    obs_ft, act_ft = robot.observation_features, robot.action_features  # readable while disconnected
    assert obs_ft["front"] == (32, 40, 3) and obs_ft["gripper.width"] is float
    assert set(act_ft) == {k for k, v in obs_ft.items() if v is float}
    with pytest.raises(DeviceNotConnectedError):
        robot.get_observation()
    robot.connect()
    with pytest.raises(DeviceAlreadyConnectedError):
        robot.connect()
    obs = robot.get_observation()
    assert set(obs) == set(obs_ft) and obs["front"].shape == (32, 40, 3)
    # the dataset side of lerobot accepts what it reports
    frame = build_dataset_frame(hw_to_dataset_features(obs_ft, "observation", use_video=False), obs, "observation")
    assert frame["observation.state"].shape == (7,)
    target = {k: obs[k] for k in act_ft}
    target["shoulder_pan.pos"] = obs["shoulder_pan.pos"] + 0.2
    target["gripper.width"] = 0.0
    sent = robot.send_action(target)
    assert sent["shoulder_pan.pos"] == pytest.approx(target["shoulder_pan.pos"])
    robot.arm.world.wait_idle(10.0)  # the sim's own ticker finishes the move
    after = robot.get_observation()
    assert after["shoulder_pan.pos"] == pytest.approx(target["shoulder_pan.pos"], abs=0.02)
    assert after["gripper.width"] < obs["gripper.width"] - 0.02
    with pytest.raises(KeyError, match="gripper.width"):
        robot.send_action({k: v for k, v in target.items() if k != "gripper.width"})
    robot.disconnect()
    assert not robot.is_connected


class TestLeRobotArm(ArmContract):
    @pytest.fixture
    def make_device(self, sim_robot: Callable[..., Any]) -> Callable[[], Any]:
        from omniact_lerobot.drivers import LeRobotArm, LeRobotArmConfig

        count = iter(range(1000))
        # A robot of its own per device (the contract builds several); real time so a move can be stopped.
        return lambda: LeRobotArm(LeRobotArmConfig(link=f"arm{next(count)}"), name="arm",
                                  robot=sim_robot(scene_cameras=(), realtime_factor=1.0))

    @pytest.fixture
    def far_joint_target(self) -> tuple[float, ...]:
        return (0.9, -1.6, 1.5, -1.4, -1.571, 0.8)

    def test_joint_names_come_from_the_robot(self, device: Any) -> None:
        assert device.joint_names == ("shoulder_pan", "shoulder_lift", "elbow", "wrist_1", "wrist_2", "wrist_3")


class TestLeRobotGripper(GripperContract):
    @pytest.fixture
    def make_device(self, sim_robot: Callable[..., Any]) -> Iterator[Callable[[], Any]]:
        from omniact_lerobot.drivers import LeRobotArm, LeRobotArmConfig, LeRobotGripper, LeRobotGripperConfig

        arms: list[Any] = []
        count = iter(range(1000))

        def make() -> Any:
            key = f"grip{next(count)}"
            arm = LeRobotArm(LeRobotArmConfig(link=key), name=key, robot=sim_robot(scene_cameras=(), realtime_factor=1.0))
            arm.configure()  # the gripper shares the arm's connection
            arms.append(arm)
            return LeRobotGripper(LeRobotGripperConfig(link=key, gripper_key="gripper.width"), name="gripper")

        yield make
        for a in arms:
            a.shutdown()
