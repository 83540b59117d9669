"""grasp_planner_node: plans how to present the object so the hand holds it with the least pull.

The object comes from the shared object parameters or ``/grasp/object`` (its pose, from the
parameters or ``/grasp/object_pose``, is ignored: the pose is what is planned). The service
``~/plan`` (``std_srvs/Trigger``) runs :func:`handgrasp_ros.planning.plan_grasps` and answers
``success`` (the plan ran and the best candidate holds within the fatigue-free limit) with a
one-line summary; a request while a plan runs is refused with that reason. Planning runs on a
worker thread: the node's other callbacks (parameters, object messages) keep being served.

Results, latched (transient local, depth 1), stamped when the plan ends, frame ``palm``:
``/grasp/plan/poses`` (PoseArray, ranked: each candidate's ``T_palm_object``),
``/grasp/plan/scores`` (Float64MultiArray, one row per candidate: total tension N, tension
ratio, hold probability, epsilon; NaN where not computed), ``/grasp/plan/verdicts``
(DiagnosticArray, one status per candidate) and ``/grasp/plan/joint_states`` (the best
candidate's stopped hand). With ``apply_best`` the best pose is also published on
``/grasp/object_pose`` so contact_node and grasp_node switch to it.

Parameters: ``hand_config``, ``mu``, ``contact_model``, ``cone_facets``, ``gravity_direction``,
``wearer_max_cable_force_N``, ``fatigue_free_fraction``, ``mode``, ``budget`` (evaluations),
``top``, ``robust_top``, ``robust_samples``, ``sigma_position_m``, ``sigma_rotation_rad``,
``sigma_mu``, ``rank`` (tension/robust/epsilon), ``plan_seed`` (the search's random draws), ``apply_best``, ``plan_on_start``,
and the object parameters. They are read when a plan starts, so a change applies to the next plan.
"""

from __future__ import annotations

import math
import sys
import threading

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseArray, PoseStamped
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.node import Node
from rclpy.task import Future
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, Header
from std_srvs.srv import Trigger

from handgrasp_ros import topics
from handgrasp_ros.evaluation import GraspSettings
from handgrasp_ros.exceptions import HandgraspError
from handgrasp_ros.hand.config import load_hand_config
from handgrasp_ros.kinematics import HandKinematics
from handgrasp_ros.nodes.bad_input import BadInputLog
from handgrasp_ros.nodes.joint_state_msg import make_joint_state
from handgrasp_ros.nodes.node_main import run_node
from handgrasp_ros.nodes.object_input import ObjectInput
from handgrasp_ros.nodes.plan_msgs import pose_stamped_msg, poses_msg, scores_msg, summary, verdicts_msg
from handgrasp_ros.nodes.qos import LATCHED, STREAM

PARAMETERS = {
    "hand_config": "",
    "mu": 0.5,
    "contact_model": "hard_finger",
    "cone_facets": 8,
    "gravity_direction": [0.0, 0.0, -1.0],
    "wearer_max_cable_force_N": 200.0,
    "fatigue_free_fraction": 0.2,
    "mode": "any_link",
    "budget": 250,
    "top": 20,
    "robust_top": 5,
    "robust_samples": 25,
    "sigma_position_m": 0.005,
    "sigma_rotation_rad": 0.05,
    "sigma_mu": 0.1,
    "rank": "tension",
    "plan_seed": 0,
    "apply_best": False,
    "plan_on_start": False,
}


class GraspPlannerNode(Node):
    def __init__(self) -> None:
        super().__init__("grasp_planner_node")
        for name, default in PARAMETERS.items():
            self.declare_parameter(name, default)
        self.object_input = ObjectInput(self)
        self.kin = HandKinematics(load_hand_config(self.get_parameter("hand_config").value or None))
        self.bad = BadInputLog(self.get_logger())
        self._lock = threading.Lock()
        self._running = False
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
        self.get_logger().info(f"grasp_planner_node: object {self.object_input.obj!r}; call ~/plan")
        if self.get_parameter("plan_on_start").value:
            self._start(Future())

    # ------------------------------------------------------------------ settings
    def _p(self, name: str):
        return self.get_parameter(name).value

    def _request(self):
        """(settings, budget, options) from the parameters; raises HandgraspError naming the bad one."""
        from handgrasp_ros.planning import PlanOptions

        g = [float(x) for x in self._p("gravity_direction")]
        if len(g) != 3 or not all(math.isfinite(x) for x in g) or math.hypot(*g) < 1e-9:
            raise HandgraspError(f"parameter gravity_direction must be a finite non-zero 3-vector, got {g}")
        model = str(self._p("contact_model"))
        if model not in ("frictionless", "hard_finger", "soft_finger"):
            raise HandgraspError(f"parameter contact_model must be frictionless, hard_finger or soft_finger, got {model!r}")
        mu, wmax, frac = float(self._p("mu")), float(self._p("wearer_max_cable_force_N")), float(self._p("fatigue_free_fraction"))
        if not (math.isfinite(mu) and mu >= 0):
            raise HandgraspError(f"parameter mu must be >= 0, got {mu}")
        if not (math.isfinite(wmax) and wmax > 0 and 0 < frac <= 1):
            raise HandgraspError("parameters wearer_max_cable_force_N must be > 0 and fatigue_free_fraction in (0, 1]")
        if int(self._p("cone_facets")) < 3:
            raise HandgraspError(f"parameter cone_facets must be >= 3, got {self._p('cone_facets')}")
        settings = GraspSettings(mu=mu, model=model, cone_facets=int(self._p("cone_facets")), gravity_direction=tuple(g),
                                 mode=str(self._p("mode")), wearer_max_cable_force_N=wmax, fatigue_free_fraction=frac)
        top = int(self._p("top"))
        options = PlanOptions(top=top, robust_top=min(int(self._p("robust_top")), max(top, 0)),
                              robust_samples=int(self._p("robust_samples")),
                              sigma_position_m=float(self._p("sigma_position_m")),
                              sigma_rotation_rad=float(self._p("sigma_rotation_rad")), sigma_mu=float(self._p("sigma_mu")),
                              rank=str(self._p("rank")), seed=int(self._p("plan_seed")))
        options.check()
        return settings, int(self._p("budget")), options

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

    def _start(self, done: Future) -> str | None:
        """Start a plan on a worker thread (completes ``done`` with (success, message)), or the reason it cannot."""
        with self._lock:
            if self._running:
                return "a plan is already running; call ~/plan again when it has finished"
            obj = self.object_input.obj
            if obj is None:
                return "no object known yet (set the object parameters or publish /grasp/object)"
            try:
                request = self._request()
            except HandgraspError as e:
                self.bad.drop("plan parameters", str(e))
                return f"bad parameters: {e}"
            self._running = True
        self.get_logger().info(f"planning {obj.name}: budget {request[1]} evaluations")
        threading.Thread(target=self._work, args=(obj, request, done), daemon=True).start()
        return None

    def _work(self, obj, request, done: Future) -> None:
        from handgrasp_ros.planning import plan_grasps

        settings, budget, options = request
        try:
            plan = plan_grasps(self.kin, obj, settings, budget, options)
            self._publish(plan)
            self.plans += 1
            line = summary(plan)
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

    def _publish(self, plan) -> None:
        header = Header(stamp=self.get_clock().now().to_msg(), frame_id=topics.PALM_FRAME)
        self.pub_poses.publish(poses_msg(plan, header))
        self.pub_scores.publish(scores_msg(plan))
        self.pub_verdicts.publish(verdicts_msg(plan, header))
        best = plan.best
        if best is not None and best.evaluation is not None:
            self.pub_joints.publish(make_joint_state(self.kin.joint_names, best.evaluation.angles, header.stamp,
                                                     topics.PALM_FRAME))
            if self._p("apply_best") and plan.holds:
                self.pub_object_pose.publish(pose_stamped_msg(best.pose, header))


def main(args: list[str] | None = None) -> int:
    # the Python executor: it resumes the coroutine service callback while the worker plans
    return run_node("grasp_planner_node", GraspPlannerNode, args, events_executor=False)


if __name__ == "__main__":
    sys.exit(main())
