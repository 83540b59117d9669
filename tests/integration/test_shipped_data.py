"""The installed package finds its own YCB objects: contact_node from the colcon install closes
on ``shape: ycb, mesh_path: YcbTennisBall`` (share/handgrasp_ros/data/ycb), as the core does;
the launch file is installed beside them."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from sensor_msgs.msg import JointState, PointCloud2

from handgrasp_ros import topics
from handgrasp_ros.contacts import close_hand
from handgrasp_ros.objects import load_ycb, pose_from_position_rpy
from handgrasp_ros.ros.contact_cloud import cloud_to_contacts
from handgrasp_ros.ros.joint_state_msg import make_joint_state

TENNIS_BALL_AT = [0.025, -0.0068, -0.072]  # config/demo.yaml's pose


def test_contact_node_closes_on_the_installed_tennis_ball(start_node, listener, kin, colcon_install, repo):
    shipped = colcon_install / "handgrasp_ros" / "share" / "handgrasp_ros" / "data" / "ycb" / "YcbTennisBall"
    assert (shipped / "collision_vhacd.obj").is_file() and (shipped / "model.urdf").is_file()
    node = start_node("contact_node", "shape:=ycb", "mesh_path:=YcbTennisBall", f"position:={TENNIS_BALL_AT}",
                      "orientation_rpy:=[0.0, 0.0, 0.0]", "mass:=0.0")  # not the default cup's
    listener.subscribe(topics.CONTACTS, PointCloud2)
    pub = listener.publisher(topics.JOINT_STATES, JointState)
    listener.wait_for_subscribers(topics.JOINT_STATES)
    listener.wait_for_publishers(topics.CONTACTS)
    stamp = listener.node.get_clock().now().to_msg()
    pub.publish(make_joint_state(kin.joint_names, kin.angles_from_folds(1.0), stamp))
    cloud = listener.wait_for(topics.CONTACTS, lambda m: any(c.header.stamp == stamp for c in m), procs=[node])[-1]
    got = cloud_to_contacts(cloud, kin.link_names)
    ball = load_ycb(repo / "data" / "ycb" / "YcbTennisBall", pose=pose_from_position_rpy(TENNIS_BALL_AT))
    want = close_hand(kin, ball).contacts_at(1.0)
    assert len(got) == len(want) >= 2
    for g, w in zip(got, want):
        assert (g.finger, g.link) == (w.finger, w.link)
        np.testing.assert_allclose(g.point, w.point, atol=1e-5)
    assert "refus" not in node.log().lower()


def test_the_launch_file_is_installed_and_names_installed_executables(colcon_install):
    """share/handgrasp_ros/launch/handgrasp.launch.xml in the install: it parses, and every node it
    starts (rerun and planner on) is an executable of the install, with params files that exist."""
    import os

    from handgrasp_ros.tools.launch_file import read_launch_file

    prefix = colcon_install / "handgrasp_ros"
    path = prefix / "share" / "handgrasp_ros" / "launch" / "handgrasp.launch.xml"
    assert path.is_file()
    nodes = read_launch_file(path).nodes({"rerun": "true", "planner": "true"})
    assert {"cable_node", "kinematics_node", "contact_node", "grasp_node", "rerun_node",
            "grasp_planner_node"} <= {n.exec for n in nodes}
    for n in nodes:
        exe = prefix / "lib" / "handgrasp_ros" / n.exec
        assert n.pkg == "handgrasp_ros" and exe.is_file() and os.access(exe, os.X_OK), exe
        assert n.params_files and all(Path(f).is_file() for f in n.params_files), n.params_files
