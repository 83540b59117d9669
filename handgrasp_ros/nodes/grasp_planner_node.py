"""grasp_planner_node: plans how to present the object so the hand holds it with the least pull.

The object is contact_node's (``object_source``, confirmed with it:
:mod:`~handgrasp_ros.nodes.object_input`; its pose is ignored: the pose is what is planned);
every plan names it (``object_revision``, ``object_id`` in each ``/grasp/plan/verdicts``
status and in ``~/plan``'s answer), and a plan is refused while the owner's current object
cannot be had here. The service
``~/plan`` (``std_srvs/Trigger``) runs :func:`handgrasp_ros.planning.plan_grasps` and answers
``success`` (the plan ran and the best candidate holds within the fatigue-free limit) with a
one-line summary; a request while a plan runs is refused with that reason. Planning runs on a
worker thread: the node's other callbacks (parameters, object messages) keep being served.
``~/cancel`` (``std_srvs/Trigger``) stops the running plan (success False when none runs), and
``plan_timeout_s`` (> 0) bounds a plan's wall time: a stopped plan ends with the best candidates
found so far (checked before every evaluation and every hold probability), publishes them like
any plan and answers ``~/plan`` with a message that says it was cancelled or timed out.

Results, latched (transient local, depth 1), stamped when the plan ends, frame ``palm``:
``/grasp/plan/poses`` (PoseArray, ranked: each candidate's ``T_palm_object``),
``/grasp/plan/scores`` (Float64MultiArray, one row per candidate: total tension N, tension
ratio, hold probability, epsilon; NaN where not computed), ``/grasp/plan/verdicts``
(DiagnosticArray, one status per candidate) and ``/grasp/plan/joint_states`` (the best
candidate's stopped hand). With ``apply_best`` the best pose is also published on
``/grasp/object_pose`` so contact_node and grasp_node switch to it.

Parameters (declared through :mod:`handgrasp_ros.nodes.parameters`, code defaults =
``config/handgrasp.yaml``): the shared ``hand_config`` (read-only), ``mu``, ``contact_model``,
``cone_facets``, ``cone``, ``gravity_direction``, ``epsilon``, ``mode``,
``wearer_max_cable_force_N``, ``fatigue_free_fraction`` (the grasp settings of
:mod:`handgrasp_ros.settings`, the values contact_node and grasp_node use, so a planned grasp is
judged as grasp_node will judge it), and its own ``budget`` (evaluations), ``top``,
``robust_top``, ``robust_samples`` (the draws the ranking uses), ``fresh_samples`` (the
independent draws of each reported hold probability), ``probability_floor``, ``push_out``,
``sigma_position_m``, ``sigma_rotation_rad``, ``sigma_mu``, ``rank``
(wearer/tension/robust/epsilon: :func:`~handgrasp_ros.planning.planner.rerank`), ``plan_seed`` (the search's random draws),
``plan_timeout_s`` (s of wall time, 0: no limit), ``apply_best`` and ``plan_on_start`` (read-only). Every value is checked (range, choices,
finite) at start-up (a bad one stops the node with one line, exit 2) and at run time (refused
with the reason); an accepted change applies to the next plan (a plan reads them when it starts).

The object follows contact_node (``object_source``, like grasp_node): the planner plans the
object the hand closes on, so ``apply_best``'s pose applies to that same object. With
``object_source:=''`` the planner's own object parameters are writable (a planner without the
pipeline).
"""

from __future__ import annotations

import math
import sys
import threading
import time

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseArray, PoseStamped
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.node import Node
from rclpy.task import Future
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, Header
from std_srvs.srv import Trigger

from handgrasp_ros import topics
from handgrasp_ros.exceptions import HandgraspError
from handgrasp_ros.hand.config import load_hand_config
from handgrasp_ros.kinematics import HandKinematics
from handgrasp_ros.nodes.bad_input import BadInputLog
from handgrasp_ros.nodes.node_main import run_node
from handgrasp_ros.nodes.object_input import ObjectInput
from handgrasp_ros.nodes.parameters import (
    CONE,
    CONE_FACETS,
    CONTACT_MODEL,
    EPSILON,
    FATIGUE_FREE_FRACTION,
    GRAVITY_DIRECTION,
    HAND_CONFIG,
    MODE,
    MU,
    STABILITY,
    TRANSMISSION,
    WEARER_MAX_CABLE_FORCE,
    Param,
    ParameterSet,
)
from handgrasp_ros.nodes.qos import LATCHED, STREAM
from handgrasp_ros.planning import PlanOptions
from handgrasp_ros.planning.planner import RANKS
from handgrasp_ros.ros.joint_state_msg import make_joint_state
from handgrasp_ros.ros.plan_msgs import pose_stamped_msg, poses_msg, scores_msg, summary, verdicts_msg
from handgrasp_ros.settings import GraspSettings, from_parameters

#: grasp_planner_node's parameters (code defaults = config/handgrasp.yaml); the object parameters
#: and ``object_source`` are added by :class:`ObjectInput` (the planner follows contact_node).
PARAMETERS = (
    HAND_CONFIG,
    MU,
    CONTACT_MODEL,
    CONE_FACETS,
    CONE,
    GRAVITY_DIRECTION,
    EPSILON,
    MODE,
    WEARER_MAX_CABLE_FORCE,
    FATIGUE_FREE_FRACTION,
    STABILITY,
    TRANSMISSION,
    Param("budget", 250, "grasp evaluations of the search", low=1, high=100000),
    Param("top", 20, "distinct candidates kept", low=1, high=1000),
    Param("robust_top", 8, "best candidates given a hold probability (at most top)", low=0, high=1000),
    Param("robust_samples", 25, "perturbed presentations per hold probability the ranking uses", low=1, high=10000),
    Param("fresh_samples", 25, "fresh perturbed presentations of each reported hold probability", low=1, high=10000),
    Param("probability_floor", 0.9, "rank wearer: the hold probability a grasp needs to rank as robust",
          low=0.0, high=1.0),
    Param("push_out", True, "perturbed presentations are pushed out of the palm and thumb before they are judged"),
    Param("sigma_position_m", 0.005, "presentation noise of the hold probability, m per axis", low=0.0, high=0.1),
    Param("sigma_rotation_rad", 0.05, "orientation noise of the hold probability, rad", low=0.0, high=math.pi),
    Param("sigma_mu", 0.1, "friction noise of the hold probability (dimensionless)", low=0.0, high=10.0),
    Param("rank", "wearer", "ranking: for the wearer (robust, then the safe pull), least tension, hold "
          "probability or epsilon", choices=RANKS),
    Param("plan_seed", 0, "seed of the search's random draws (plans are reproducible)", low=0, high=2**31 - 1),
    Param("plan_timeout_s", 0.0, "wall time after which a plan stops with the best so far, s (0: no limit)",
          low=0.0, high=86400.0),
    Param("apply_best", False, "publish the best pose of a plan that holds on /grasp/object_pose"),
    Param("plan_on_start", False, "plan once at start-up (else on ~/plan)",
          read_only="it is read at start-up only: call ~/plan to plan now"),
)
#: Read when a plan starts (a change applies to the next plan).
PLAN_PARAMETERS = tuple(p.name for p in PARAMETERS if not p.read_only)


def request_from_values(values) -> tuple[GraspSettings, int, PlanOptions]:
    """(settings, budget, options) of the planner's (already range-checked) parameter values.

    Raises :class:`~handgrasp_ros.exceptions.HandgraspError` for a combination the planner refuses."""
    settings = from_parameters(values)
    top = int(values["top"])
    options = PlanOptions(top=top, robust_top=min(int(values["robust_top"]), top),
                          robust_samples=int(values["robust_samples"]),
                          sigma_position_m=float(values["sigma_position_m"]),
                          sigma_rotation_rad=float(values["sigma_rotation_rad"]), sigma_mu=float(values["sigma_mu"]),
                          rank=str(values["rank"]), seed=int(values["plan_seed"]),
                          fresh_samples=int(values["fresh_samples"]),
                          probability_floor=float(values["probability_floor"]), push_out=bool(values["push_out"]))
    options.check()
    return settings, int(values["budget"]), options


class GraspPlannerNode(Node):
    def __init__(self) -> None:
        super().__init__("grasp_planner_node")
        self.params = ParameterSet(self, PARAMETERS)
        self.object_input = ObjectInput(self, self.params, owner=False)
        request_from_values(self.params.values())  # a refused combination stops the node at start-up
        self.params.on_change(PLAN_PARAMETERS, self._prepare_plan_parameters)
        self.kin = HandKinematics(load_hand_config(self.params["hand_config"] or None))
        self.bad = BadInputLog(self.get_logger())
        self._lock = threading.Lock()
        self._running = False
        self._cancel = threading.Event()  # set by ~/cancel, read by the running plan
        self.plans = 0
        self.pub_poses = self.create_publisher(PoseArray, topics.PLAN_POSES, LATCHED)
        self.pub_scores = self.create_publisher(Float64MultiArray, topics.PLAN_SCORES, LATCHED)
        self.pub_verdicts = self.create_publisher(DiagnosticArray, topics.PLAN_VERDICTS, LATCHED)
        self.pub_joints = self.create_publisher(JointState, topics.PLAN_JOINT_STATES, LATCHED)
        self.pub_object_pose = self.create_publisher(PoseStamped, topics.OBJECT_POSE, STREAM)
        self.object_input.subscribe(self.bad)
        # reentrant: the awaiting service callback must not hold the default (mutually exclusive)
        # group, which serves the parameters, the object topics and a second ~/plan request
        self.create_service(Trigger, "~/plan", self.on_plan, callback_group=ReentrantCallbackGroup())
        self.create_service(Trigger, "~/cancel", self.on_cancel)
        self.get_logger().info(f"grasp_planner_node: object {self.object_input.obj!r}; call ~/plan")
        if self.params["plan_on_start"]:
            self._start(Future())

    # ------------------------------------------------------------------ settings
    @staticmethod
    def _prepare_plan_parameters(values, changed):
        """A run-time change: refused (HandgraspError) when the planner would refuse it; nothing to
        apply now, the next plan reads the parameters."""
        request_from_values(values)
        return None

    # ------------------------------------------------------------------ service
    async def on_plan(self, request, response):
        done = Future()
        refused = self._start(done)
        if refused is not None:
            response.success, response.message = False, refused
            return response
        # the worker thread completes it; meanwhile the executor serves the other callbacks
        response.success, response.message = await done
        return response

    def on_cancel(self, request, response):
        """Ask the running plan to stop (it ends with the best found so far and answers its ~/plan)."""
        with self._lock:
            running = self._running
            if running:
                self._cancel.set()
        response.success = running
        response.message = ("cancelling the running plan: it ends with the best found so far" if running
                            else "no plan is running")
        return response

    def _start(self, done: Future) -> str | None:
        """Start a plan on a worker thread (completes ``done`` with (success, message)), or the reason it cannot."""
        with self._lock:
            if self._running:
                return "a plan is already running; call ~/plan again when it has finished"
            state = self.object_input.state()
            if not state.ok:
                return f"the object cannot be had: {state.reason}"
            obj = state.obj
            if obj is None:
                return "no object known yet (set the object parameters or publish /grasp/object)"
            try:
                request = request_from_values(self.params.values())
            except HandgraspError as e:
                self.bad.drop("plan parameters", str(e))
                return f"bad parameters: {e}"
            timeout = float(self.params["plan_timeout_s"])
            self._cancel.clear()
            self._running = True
        self.get_logger().info(f"planning {obj.name} (object revision {state.revision}, id {state.object_id}): "
                               f"budget {request[1]} evaluations" + (f", timeout {timeout:g} s" if timeout > 0 else ""))
        threading.Thread(target=self._work, args=(state, request, timeout, done), daemon=True).start()
        return None

    def _work(self, state, request, timeout: float, done: Future) -> None:
        from handgrasp_ros.planning import plan_grasps

        settings, budget, options = request
        deadline = time.monotonic() + timeout if timeout > 0 else math.inf

        def stop() -> str | None:
            if self._cancel.is_set():
                return "cancelled"
            return f"timed out after {timeout:g} s" if time.monotonic() >= deadline else None

        try:
            plan = plan_grasps(self.kin, state.obj, settings, budget, options, stop=stop)
            self._publish(plan, state)
            self.plans += 1
            line = f"{summary(plan)} (object revision {state.revision}, id {state.object_id})"
            self.get_logger().info(f"plan {self.plans}: {line}")
            result = (bool(plan.holds), line)
        except HandgraspError as e:
            self.bad.drop("plan", str(e))
            result = (False, f"plan failed: {e}")
        except Exception as e:  # noqa: BLE001 - a worker must always complete the request
            self.get_logger().error(f"plan failed: {type(e).__name__}: {e}")
            result = (False, f"plan failed: {type(e).__name__}: {e}")
        finally:
            with self._lock:
                self._running = False
        done.set_result(result)

    def _publish(self, plan, state) -> None:
        header = Header(stamp=self.get_clock().now().to_msg(), frame_id=topics.PALM_FRAME)
        self.pub_poses.publish(poses_msg(plan, header))
        self.pub_scores.publish(scores_msg(plan))
        self.pub_verdicts.publish(verdicts_msg(plan, header, state.key_values()))
        best = plan.best
        if best is not None and best.evaluation is not None:
            self.pub_joints.publish(make_joint_state(self.kin.joint_names, best.evaluation.angles, header.stamp,
                                                     topics.PALM_FRAME))
            if self.params["apply_best"] and plan.holds:
                self.pub_object_pose.publish(pose_stamped_msg(best.pose, header))


def main(args: list[str] | None = None) -> int:
    # the Python executor: it resumes the coroutine service callback while the worker plans
    return run_node("grasp_planner_node", GraspPlannerNode, args, events_executor=False)


if __name__ == "__main__":
    sys.exit(main())
