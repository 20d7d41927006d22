"""End to end over the Nav2 driver: the hardware-agnostic navigate_to and
get_observation on a deployment whose base is ``nav2.base`` (talking rosbridge
to the loopback server over the MuJoCo home base), and one task of the
navigation suite run by the suite's own runner and scorer."""

from __future__ import annotations

from typing import Any

import pytest

for _needed in ("roslibpy", "websockets", "mujoco"):  # the nav2 test extra
    pytest.importorskip(_needed)

from omniact_sdk.actions import ResultCode  # noqa: E402


def test_navigate_to_and_get_observation_run_on_the_nav2_base(rosbridge, home_world, make_plugin_host):
    from omniact_sdk.physical import GetObservation, NavigateTo, StrategyBook
    from omniact_sdk.physical.strategies import STRATEGY_BOOK
    from omniact_sdk.skills import SkillContext
    from omniact_sim_mujoco.drivers import SimCamera, SimCameraConfig

    from omniact_nav2.base import Nav2Base, Nav2Config

    places = {n: p.model_dump() for n, p in rosbridge.base.config.locations.items()}
    base = Nav2Base(Nav2Config(url=rosbridge.url, locations=places), name="base")
    head = SimCamera(SimCameraConfig(camera="base_camera", scene="home"), world=home_world, name="head")
    book = StrategyBook.from_host(make_plugin_host("nav2", "sim_mujoco.*"))
    with base, head:
        ctx = SkillContext(devices={"base": base, "head": head}, resources={STRATEGY_BOOK: book})
        nav = NavigateTo()
        out = nav.execute(nav.Params(target_location="entrance"), ctx)
        assert out.code is ResultCode.OK, out.message
        assert out.data["location"] == "entrance" and rosbridge.base.status().location == "entrance"
        obs = GetObservation()
        seen = obs.execute(obs.Params(target="umbrella"), ctx)
    assert seen.code is ResultCode.OK, seen.message
    assert "umbrella" in seen.data["visible_objects"]


@pytest.mark.slow
def test_a_navigation_task_runs_end_to_end_over_nav2(tmp_path):
    from omniact_bench.tasks import load_suite
    from omniact_bench.tasks.runner import TaskRunner
    from omniact_sdk.config import parse_deployment
    from omniact_sim_mujoco.drivers import SimBase, SimBaseConfig

    from omniact_nav2.loopback import RosbridgeServer

    class Nav2Runner(TaskRunner):
        """The suite's runner with the base swapped for nav2.base: Nav2 is played
        by the loopback server over the run's own simulated base."""

        served: list[Any] = []
        goals: list[dict] = []  # the NavigateToPose goals the loopback server received

        def deployment(self, task: Any, world_key: str, prefix: str) -> Any:
            data = super().deployment(task, world_key, prefix).model_dump()
            robot = SimBase(SimBaseConfig(world=world_key), name="robot")
            robot.configure()
            robot.activate()
            server = RosbridgeServer(robot).start()
            self.served.append((server, robot))
            places = {n: p.model_dump() for n, p in robot.config.locations.items()}
            data["devices"]["base"] = {"driver": "nav2.base",
                                       "config": {"url": server.url, "locations": places, "max_speed": 0.6}}
            return parse_deployment(data, source=f"{task.id} over nav2")

        def run(self, task: Any, index: int, **kw: Any) -> Any:
            try:
                return super().run(task, index, **kw)
            finally:
                while self.served:
                    server, robot = self.served.pop()
                    self.goals += [op for op in server.ops if op.get("op") == "send_action_goal"]
                    server.close()
                    robot.shutdown()

    suite = load_suite()
    task = suite.task("n-l1-corner-station")
    with Nav2Runner(suite, config="no_monitor", runs_root=tmp_path / "runs") as runner:
        record = runner.run(task, 0)
    assert record.score.e2e, (record.outcome, record.final_report, record.score)
    assert record.score.sub == 1.0
    assert len(runner.goals) == 2  # corner_area, then manipulation_station, both over rosbridge
    assert all(g["action_type"] == "nav2_msgs/action/NavigateToPose" for g in runner.goals)
