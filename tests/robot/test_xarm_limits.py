"""The xArm driver sets, reads back and enforces the controller's own limits.

``RecordingXArm`` is a test double of ``XArmAPI``: it records every call with its arguments and
returns the codes and read-backs a test gives it. It does not simulate a controller.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from covillm.geometry.transforms import make_T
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

    def get_reduced_states(self) -> tuple[int, list[Any]]:
        self.calls.append(("get_reduced_states", (), {}))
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
