"""cable_node: body input (wrist angle or cable excursion) -> fold -> all 14 joint states.

Subscribes ``/hand/wrist_angle`` and ``/hand/cable_excursion`` (std_msgs/Float64), or
plays a built-in profile (``profile``: hold | ramp | sine). Publishes
``/hand/joint_states`` at ``rate_hz`` (and at once on every accepted input),
``/hand/fold`` and ``/robot_description`` (transient local).
"""

from __future__ import annotations

import sys

from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64, String

from handgrasp_ros import topics
from handgrasp_ros.exceptions import HandgraspError
from handgrasp_ros.hand.cable import CableModel
from handgrasp_ros.hand.config import load_hand_config
from handgrasp_ros.hand.profiles import PROFILES, fold_profile
from handgrasp_ros.hand.urdf import generate_urdf
from handgrasp_ros.nodes.bad_input import BadInputLog
from handgrasp_ros.nodes.node_main import drain_until_quiet, run_node
from handgrasp_ros.nodes.parameters import HAND_CONFIG, Param, ParameterSet
from handgrasp_ros.nodes.qos import LATCHED, STREAM, input_qos
from handgrasp_ros.ros.joint_state_msg import make_joint_state

#: cable_node's parameters (code defaults = config/handgrasp.yaml).
PARAMETERS = (
    HAND_CONFIG,
    Param("rate_hz", 100.0, "joint-state rate without input, Hz", low=0.0, high=2000.0, low_open=True),
    Param("profile", "", "built-in fold profile; empty: follow /hand/wrist_angle and /hand/cable_excursion",
          choices=("",) + PROFILES),
    Param("profile_period", 4.0, "profile period, s", low=0.0, high=3600.0, low_open=True),
    Param("profile_amplitude", 1.0, "fold reached by the profile", low=0.0, high=1.0),
    Param("initial_fold", 0.0, "fold before the first input", low=0.0, high=1.0,
          read_only="the fold at start-up only: move the hand with /hand/wrist_angle or /hand/cable_excursion"),
)


class CableNode(Node):
    def __init__(self) -> None:
        super().__init__("cable_node")
        self.params = ParameterSet(self, PARAMETERS)
        config = load_hand_config(self.params["hand_config"] or None)
        self.cable = CableModel(config)
        self.joint_names = config.joint_names
        self.bad = BadInputLog(self.get_logger())
        self.fold = float(self.params["initial_fold"])
        self.profile = str(self.params["profile"])
        self.period = float(self.params["profile_period"])
        self.amplitude = float(self.params["profile_amplitude"])
        rate = float(self.params["rate_hz"])
        self.params.on_change(("rate_hz", "profile", "profile_period", "profile_amplitude"), self._prepare)

        self.pub_js = self.create_publisher(JointState, topics.JOINT_STATES, STREAM)
        self.pub_fold = self.create_publisher(Float64, topics.FOLD, STREAM)
        self.pub_urdf = self.create_publisher(String, topics.ROBOT_DESCRIPTION, LATCHED)
        self.pub_urdf.publish(String(data=generate_urdf(config)))
        self.create_subscription(Float64, topics.WRIST_ANGLE, self.on_wrist_angle, input_qos("cable_node", topics.WRIST_ANGLE))
        self.create_subscription(Float64, topics.CABLE_EXCURSION, self.on_excursion, input_qos("cable_node", topics.CABLE_EXCURSION))
        self._t0 = self.get_clock().now()
        self._published_since_tick = False
        self.published = 0
        self.received = 0  # wrist angles and cable excursions taken
        self._first_stamp = self._last_stamp = None
        self.timer = self.create_timer(1.0 / rate, self.on_timer)
        self.get_logger().info(
            f"cable_node: {len(self.joint_names)} joints at {rate:g} Hz"
            + (f", profile {self.profile} (period {self.period:g} s, amplitude {self.amplitude:g})" if self.profile else "")
        )

    def _prepare(self, values, changed):
        """rate_hz, profile, profile_period, profile_amplitude at run time (the next tick uses them)."""
        def commit() -> None:
            if "rate_hz" in changed:
                self.timer.cancel()
                self.destroy_timer(self.timer)
                self.timer = self.create_timer(1.0 / float(values["rate_hz"]), self.on_timer)
            if "profile" in changed:
                self.profile = str(values["profile"])
                self._t0 = self.get_clock().now()
            self.period = float(values["profile_period"])
            self.amplitude = float(values["profile_amplitude"])

        return commit

    def _accept(self, kind: str, convert, value: float) -> None:
        self.received += 1
        try:
            cmd = convert(value)
        except HandgraspError as e:
            self.bad.drop(kind, str(e))
            return
        if cmd.clamped:
            self.bad.warn_once(f"{kind} clamped", f"fold {cmd.s_unclamped:.4f} clamped to {cmd.s:.4f}")
        self.profile = ""  # a person's input takes over from any demo profile
        self.fold = cmd.s
        self.publish()

    def on_wrist_angle(self, msg: Float64) -> None:
        self._accept("wrist angle", self.cable.fold_from_wrist_angle, msg.data)

    def on_excursion(self, msg: Float64) -> None:
        self._accept("cable excursion", self.cable.fold_from_excursion, msg.data)

    def on_timer(self) -> None:
        if self.profile:
            t = (self.get_clock().now() - self._t0).nanoseconds * 1e-9
            self.fold = fold_profile(self.profile, t, self.period, self.amplitude)
            self.publish()
        elif not self._published_since_tick:
            self.publish()
        self._published_since_tick = False

    def publish(self) -> None:
        now = self.get_clock().now()
        self.pub_js.publish(make_joint_state(self.joint_names, self.cable.joint_angles(self.fold), now.to_msg()))
        self.pub_fold.publish(Float64(data=self.fold))
        self._published_since_tick = True
        self.published += 1
        self._last_stamp = now.nanoseconds
        if self._first_stamp is None:
            self._first_stamp = self._last_stamp

    def drain(self, executor) -> None:
        """At a stop: the inputs still queued are taken (:func:`drain_until_quiet`)."""
        drain_until_quiet(executor, lambda: self.received)

    def finish(self) -> None:
        """At shutdown: how many joint states went out (benchmarks read this line), what was dropped."""
        dropped = ", ".join(f"{k}: {v}" for k, v in self.bad.counts.items()) or "none"
        print(f"cable_node: published {self.published} joint states, stamps {self._first_stamp} to "
              f"{self._last_stamp} ns; dropped inputs: {dropped}", flush=True)


def main(args: list[str] | None = None) -> int:
    return run_node("cable_node", CableNode, args)


if __name__ == "__main__":
    sys.exit(main())
