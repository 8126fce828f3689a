"""The xArm driver sets, reads back and enforces the controller's own limits.

``RecordingXArm`` is a test double of ``XArmAPI``: it records every call with its arguments and
returns the codes and read-backs a test gives it. It does not simulate a controller.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from covillm.config import CellConfig
from covillm.geometry.transforms import make_T
from covillm.robot.base import RobotError
from covillm.robot.xarm import XArmConfig, XArmRobot, driver
from covillm.robot.xarm.codes import XArmControllerError, XArmLimitError
from covillm.robot.xarm.limits import ControllerLimits, XArmLimitsMismatchError

DOWN = np.diag([1.0, -1.0, -1.0])


class RecordingXArm:
    def __init__(self, ip: str, **kwargs: Any) -> None:
        self.ip, self.kwargs = ip, kwargs
        self.calls: list[tuple[str, tuple[Any, ...], dict[str, Any]]] = []
        self.connected = False
        self.version_number = (2, 4, 0)
        self.reduced_states: list[Any] = []
        self.codes: dict[str, list[int]] = {}
        self.only_check_result = 0
        self.callback: Any = None
        self.err_warn = [0, 0]

    def __getattr__(self, name: str) -> Any:
        def call(*args: Any, **kwargs: Any) -> Any:
            self.calls.append((name, args, kwargs))
            queue = self.codes.get(name)
            return queue.pop(0) if queue else 0

        return call

    def connect(self) -> None:
        self.connected = True

    def disconnect(self) -> None:
        self.connected = False

    def get_reduced_states(self, is_radian: bool | None = None) -> tuple[int, list[Any]]:
        self.calls.append(("get_reduced_states", (), {"is_radian": is_radian}))
        return 0, self.reduced_states

    def get_err_warn_code(self) -> tuple[int, list[int]]:
        self.calls.append(("get_err_warn_code", (), {}))
        return 0, list(self.err_warn)

    def register_error_warn_changed_callback(self, callback: Any) -> bool:
        self.calls.append(("register_error_warn_changed_callback", (callback,), {}))
        self.callback = callback
        return True

    def names(self) -> list[str]:
        return [c[0] for c in self.calls]

    def args(self, name: str) -> list[tuple[Any, ...]]:
        return [c[1] for c in self.calls if c[0] == name]


GOOD = [1, [700, 100, 450, -450, 650, 0], 100, 180.0, [], 1, 0]
"""What a controller reports after the default config's limits (firmware > 1.2.11)."""


class Factory:
    """Stands in for the ``XArmAPI`` class: each call makes a :class:`RecordingXArm`."""

    def __init__(self) -> None:
        self.made: list[RecordingXArm] = []
        self.states: list[Any] = GOOD

    def __call__(self, ip: str, **kwargs: Any) -> RecordingXArm:
        api = RecordingXArm(ip, **kwargs)
        api.reduced_states = self.states
        self.made.append(api)
        return api


@pytest.fixture
def factory(monkeypatch: pytest.MonkeyPatch) -> Factory:
    f = Factory()
    monkeypatch.setattr(driver, "XArmAPI", f)
    return f


def _connected(factory: Factory, cfg: XArmConfig | None = None) -> tuple[XArmRobot, RecordingXArm]:
    robot = XArmRobot(cfg or XArmConfig())
    robot.connect()
    return robot, factory.made[-1]


def test_connect_sets_the_box_in_mm_then_enables_reduced_mode(factory: Factory) -> None:
    robot, api = _connected(factory)
    names = api.names()
    # Box of the default config: x 0.10–0.70, y −0.45–0.45, z 0–0.65 m, as [x_max, x_min, ...] mm.
    assert api.args("set_reduced_tcp_boundary") == [([700, 100, 450, -450, 650, 0],)]
    assert api.args("set_reduced_max_tcp_speed") == [(100,)]  # 0.10 m/s
    assert names.index("set_reduced_tcp_boundary") < names.index("set_reduced_mode")
    assert names.index("set_reduced_max_tcp_speed") < names.index("set_reduced_mode")
    assert api.args("set_reduced_mode") == [(True,)]
    assert api.args("set_fence_mode") == [(True,)]
    assert api.args("set_collision_sensitivity") == [(3,)]
    assert api.args("set_collision_tool_model") == [(9,)]  # the Gripper G2
    assert names.index("get_reduced_states") < names.index("register_error_warn_changed_callback")
    assert robot.motion_enabled and robot.only_check


def test_the_box_is_rounded_inward_to_whole_mm(factory: Factory) -> None:
    cfg = XArmConfig(workspace_min=(0.1004, -0.4506, 0.0101),
                     workspace_max=(0.6999, 0.4494, 0.6509), speed_max=0.0805)
    lim = ControllerLimits.from_config(cfg)
    assert lim.boundary_mm == (699, 101, 449, -450, 650, 11)
    assert lim.max_tcp_speed_mm_s == 80


@pytest.mark.parametrize(("states", "words"), [
    ([0, [700, 100, 450, -450, 650, 0], 100, 180.0, [], 1, 0], "reduced mode is off"),
    ([1, [800, 100, 450, -450, 650, 0], 100, 180.0, [], 1, 0], "TCP boundary"),
    ([1, [700, 100, 450, -450, 650, 0], 250, 180.0, [], 1, 0], "reduced TCP speed 250"),
    ([1, [700, 100, 450, -450, 650, 0], 100, 180.0, [], 0, 0], "fence mode"),
])
def test_a_mismatch_refuses_to_move(factory: Factory, states: list[Any], words: str) -> None:
    factory.states = states
    robot = XArmRobot()
    with pytest.raises(XArmLimitsMismatchError, match=words):
        robot.connect()
    assert not robot.motion_enabled
    api = factory.made[-1]
    assert "set_position" not in api.names() and not api.connected


def test_every_move_is_checked_first_where_the_firmware_can(factory: Factory) -> None:
    robot, api = _connected(factory)
    robot.move_to(make_T(DOWN, [0.4, 0.0, 0.3]))
    names = [n for n in api.names() if n in ("set_only_check_type", "set_position")]
    assert names == ["set_only_check_type", "set_position", "set_only_check_type", "set_position"]
    assert api.args("set_only_check_type") == [(1,), (0,)]
    x = [c[2] for c in api.calls if c[0] == "set_position"][-1]
    assert (x["x"], x["z"], x["speed"]) == pytest.approx((400.0, 300.0, 100.0))
    api.codes["set_position"] = [-6]  # the check refuses: the real move is never sent
    api.only_check_result = 23
    n_moves = len(api.args("set_position"))
    with pytest.raises(XArmLimitError, match="only_check_result 23"):
        robot.move_to(make_T(DOWN, [0.4, 0.1, 0.3]))
    assert len(api.args("set_position")) == n_moves + 1
    assert api.args("set_only_check_type")[-1] == (0,)


def test_old_firmware_moves_without_the_check(factory: Factory) -> None:
    robot, api = _connected(factory)
    robot.only_check = False
    robot.move_to(make_T(DOWN, [0.4, 0.0, 0.3]))
    assert "set_only_check_type" not in api.names()


def test_the_error_callback_stops_the_next_command(factory: Factory) -> None:
    robot, api = _connected(factory)
    api.callback({"error_code": 22, "warn_code": 0})
    with pytest.raises(XArmControllerError, match="C22"):
        robot.move_to(make_T(DOWN, [0.4, 0.0, 0.3]))
    assert not robot.motion_enabled


def test_verify_limits_reads_back(factory: Factory) -> None:
    robot, api = _connected(factory)
    assert "reduced mode on" in robot.verify_limits()
    api.reduced_states = [1, [700, 100, 450, -450, 600, 0], 100, 180.0, [], 1, 0]
    with pytest.raises(XArmLimitsMismatchError, match="TCP boundary"):
        robot.verify_limits()
    api.err_warn = [0, 11]
    with pytest.raises(XArmControllerError, match="W11"):
        robot.verify_limits()


JOINTS_RAD = ((-3.0, 3.0), (-2.0, 2.0), (-3.5, 0.1), (-3.0, 3.0), (-1.6, 3.0), (-6.0, 6.0))
JOINTS_DEG = [round(math.degrees(v), 2) for pair in JOINTS_RAD for v in pair]
"""What the SDK reads back for JOINTS_RAD (degrees, rounded to 0.01°), J1 min, J1 max, …"""


def _states(joints: list[float]) -> list[Any]:
    return [1, [700, 100, 450, -450, 650, 0], 100, 180.0, [*joints, 0.0, 0.0], 1, 0]


def test_configured_joint_ranges_are_set_in_degrees_and_read_back(factory: Factory) -> None:
    factory.states = _states(JOINTS_DEG)
    robot, api = _connected(factory, XArmConfig(joint_ranges=JOINTS_RAD))
    (call,) = [c for c in api.calls if c[0] == "set_reduced_joint_range"]
    assert call[2] == {"is_radian": False}
    assert call[1][0] == pytest.approx([math.degrees(v) for p in JOINTS_RAD for v in p])
    assert call[1][0][:2] == pytest.approx([-171.887, 171.887], abs=1e-3)  # ±3 rad
    names = api.names()
    assert names.index("set_reduced_joint_range") < names.index("set_reduced_mode")
    assert [c[2] for c in api.calls if c[0] == "get_reduced_states"] == [{"is_radian": False}]
    assert robot.motion_enabled
    assert "joint ranges as configured" in robot.verify_limits()


def test_no_joint_ranges_configured_none_set(factory: Factory) -> None:
    robot, api = _connected(factory)
    assert "set_reduced_joint_range" not in api.names()
    assert "joint ranges" not in robot.verify_limits()


@pytest.mark.parametrize(("joints", "words"), [
    # the SDK clipped J3 to an arm's own -219°: the controller's range is not the config's
    ([*JOINTS_DEG[:4], -219.0, JOINTS_DEG[5], *JOINTS_DEG[6:]], r"J3 range \[-219, 5.73\]°"),
    ([*JOINTS_DEG[:-1], JOINTS_DEG[-1] - 0.05], "J6 range"),
    ([], "reports no joint ranges"),
])
def test_joint_range_mismatch_refuses_to_move(factory: Factory, joints: list[float],
                                              words: str) -> None:
    factory.states = _states(joints) if joints else GOOD
    robot = XArmRobot(XArmConfig(joint_ranges=JOINTS_RAD))
    with pytest.raises(XArmLimitsMismatchError, match=words):
        robot.connect()
    api = factory.made[-1]
    assert not robot.motion_enabled and not api.connected
    assert "set_position" not in api.names()


def test_joint_ranges_come_from_the_cell_config() -> None:
    cfg = CellConfig.model_validate({"robot": {"joint_ranges": [list(p) for p in JOINTS_RAD]}})
    assert XArmConfig.from_settings(cfg.robot).joint_ranges == JOINTS_RAD
    with pytest.raises(ValueError, match="6 \\[min, max\\] pairs"):
        CellConfig.model_validate({"robot": {"joint_ranges": [[-1.0, 1.0]] * 5}})
    with pytest.raises(ValueError, match="J2: need"):
        CellConfig.model_validate({"robot": {"joint_ranges": [[-1.0, 1.0], [1.0, -1.0]]
                                             + [[-1.0, 1.0]] * 4}})
    with pytest.raises(RobotError, match="min must be below"):
        XArmConfig(joint_ranges=((0.0, 0.0),) * 6)
