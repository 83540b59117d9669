"""The one URDF parse and the planar finger chain: against Pinocchio, and a hand with one tilted
joint axis, where every fast path declines with its reason and the general chain agrees with
Pinocchio."""

from __future__ import annotations

import math

import numpy as np
import pytest

from handgrasp_ros.contacts import CONTACT, FirstContactSolver
from handgrasp_ros.contacts.hand_geometry import HandGeometry
from handgrasp_ros.exceptions import HandgraspError, UrdfError
from handgrasp_ros.hand.chain import HandTree, PlanarChain, planar_chain, plane_links, plane_points, plane_tip, plane_tips
from handgrasp_ros.hand.urdf import generate_urdf
from handgrasp_ros.kinematics import HandKinematics
from handgrasp_ros.kinematics.dls import DlsSolver
from handgrasp_ros.kinematics.fabrik import FabrikSolver
from handgrasp_ros.objects import pose_from_position_rpy, sphere
from handgrasp_ros.spatial import quat_to_matrix

#: the index PIP axis of the tilted hand: 0.2 rad off the finger's axis (0, 1, 0), about x
TILT = 0.2
TILTED_AXIS = (0.0, math.cos(TILT), math.sin(TILT))


@pytest.fixture(scope="module")
def tilted(hand_config):
    urdf = generate_urdf(hand_config)
    block = urdf[urdf.index('<joint name="index_pip"'):]
    block = block[: block.index("</joint>")]
    assert '<axis xyz="0 1 0"/>' in block
    urdf = urdf.replace(block, block.replace('<axis xyz="0 1 0"/>', '<axis xyz="0 {!r} {!r}"/>'.format(*TILTED_AXIS[1:])))
    return HandKinematics(hand_config, urdf=urdf)


def _random_angles(kin, rng):
    return rng.uniform(0.0, 1.2, kin.n_joints)


def test_the_planar_chain_matches_pinocchio(kin):
    rng = np.random.default_rng(3)
    assert set(kin.planar_chains) == set(kin.config.finger_names) and not kin.not_planar
    for _ in range(20):
        q = _random_angles(kin, rng)
        poses = kin.link_poses(q)
        tips = kin.fingertip_positions(q)
        for i, f in enumerate(kin.config.fingers):
            chain = kin.planar_chains[f.name]
            th = q[kin.cable.finger_slice(f.name)]
            os, _phi = chain.origins_at(th, chain.n - 1)
            for link, o in zip(f.link_names, os):
                np.testing.assert_allclose(o, poses[link][:3, 3], rtol=0, atol=1e-15)
            np.testing.assert_allclose(chain.tip_position(th), tips[i], rtol=0, atol=1e-15)
            for k, (_name, _o, w) in enumerate(chain.joint_frames(th, chain.n - 1)):
                np.testing.assert_allclose(w, poses[f.link_names[k]][:3, 1], rtol=0, atol=1e-15)  # the URDF axis is y
            # on the cam line the fold form gives the same origins
            s = float(rng.uniform(0.0, 1.0))
            os_fold = chain.origins(s, chain.n - 1)
            os_ang, _ = chain.origins_at(np.asarray(chain.rates) * s, chain.n - 1)
            np.testing.assert_allclose(os_fold, os_ang, rtol=0, atol=1e-15)


def test_fabrik_reads_the_planar_chain(kin):
    fabrik = FabrikSolver(kin.config, chains=kin.planar_chains)
    rng = np.random.default_rng(4)
    for f in kin.config.fingers:
        c = fabrik.chain(f.name)
        assert c.L == (*kin.planar_chains[f.name].lengths, f.link_lengths[-1])
        for _ in range(10):
            q = _random_angles(kin, rng)
            th = q[kin.cable.finger_slice(f.name)]
            np.testing.assert_allclose(c.tip_palm(th), kin.fingertip_positions(q)[kin.config.finger_names.index(f.name)],
                                       rtol=0, atol=1e-15)


def test_hand_geometry_and_kinematics_share_one_parse(kin):
    hand = HandGeometry.from_kinematics(kin)
    assert hand.tree is kin.tree
    assert hand.joints["index_middle"].name == "index_pip"
    radius, (e0, e1) = kin.tree.capsule("index_middle")
    assert radius == kin.config.finger("index").link_radii[1]
    np.testing.assert_allclose(e1, (kin.config.finger("index").link_lengths[1], 0.0, 0.0), atol=1e-15)
    np.testing.assert_allclose(e0, (0.0, 0.0, 0.0), atol=1e-15)


def test_a_tilted_axis_turns_the_fast_paths_off_with_the_reason(tilted):
    assert set(tilted.not_planar) == {"index"}
    reason = tilted.not_planar["index"]
    assert "index_pip" in reason and "not parallel" in reason
    assert set(tilted.planar_chains) == {"thumb", "middle", "ring", "pinky"}
    solver = FirstContactSolver(tilted)
    assert solver.not_planar == {"index": reason}
    assert solver.fingers["index"].planar is None and solver.fingers["index"].packed is None
    assert solver.sweep("index") is solver.fingers["index"].general
    assert all(solver.fingers[f].planar is not None for f in ("thumb", "middle", "ring", "pinky"))
    fabrik = FabrikSolver(tilted.config, chains={**tilted.not_planar, **tilted.planar_chains})
    assert set(fabrik.declined) == {"index"}
    with pytest.raises(HandgraspError, match="index_pip"):
        fabrik.solve("index", (0.1, 0.0, -0.03))
    assert fabrik.solve("middle", (0.1, 0.0, -0.03)).finger == "middle"
    dls = DlsSolver(tilted)
    with pytest.raises(HandgraspError, match="index_pip"):
        dls.solve("index", (0.1, 0.0, -0.03))


def test_the_tilted_hand_agrees_with_pinocchio(tilted):
    """FK on the tree's general chain and the fold Jacobians (general path for the index)."""
    rng = np.random.default_rng(6)
    links = [l for l in tilted.link_names if l != "palm"]
    for _ in range(10):
        q = _random_angles(tilted, rng)
        poses = tilted.link_poses(q)
        by_name = dict(zip(tilted.joint_names, q))
        pts = np.array([poses[l][:3, 3] + poses[l][:3, :3] @ rng.uniform(-0.01, 0.01, 3) for l in links])
        J = tilted.fold_jacobians(links, pts, q)
        for c, link in enumerate(links):
            p, qr = tilted.tree.link_pose(link, by_name)
            np.testing.assert_allclose(p, poses[link][:3, 3], rtol=0, atol=1e-15)
            np.testing.assert_allclose(quat_to_matrix(qr), poses[link][:3, :3], rtol=0, atol=1e-14)
            f = tilted.finger_of_link(link)
            ref = tilted.point_jacobian(link, pts[c], q)[:, tilted.cable.finger_slice(f)] @ tilted.cable.joint_per_fold(f)
            np.testing.assert_allclose(J[c], ref, rtol=0, atol=1e-13)
        tip = tilted.tip_jacobian("index", q)[:, tilted.cable.finger_slice("index")] @ tilted.cable.joint_per_fold("index")
        np.testing.assert_allclose(tilted.fold_jacobian("index", q), tip, rtol=0, atol=1e-13)
    # the tilt moves the index's distal link out of the plane of its proximal link
    q = tilted.angles_from_folds(0.8)
    poses = tilted.link_poses(q)
    assert abs(poses["index_distal"][1, 3] - poses["index_proximal"][1, 3]) > 1e-3


def test_first_contact_on_the_tilted_hand_agrees_with_pinocchio(kin, tilted):
    """The index searches on the general chain; Pinocchio's link poses at the stop touch the
    object (distance in [0, gap_tol]) and are clear just before; the tilt changes the stop."""
    obj = sphere(0.03, pose=pose_from_position_rpy([0.08, 0.0, -0.05]))
    solver = FirstContactSolver(tilted)
    r = solver.close_hand(obj).results["index"]
    assert r.status == CONTACT
    flat = FirstContactSolver(kin).close_hand(obj).results["index"]
    assert abs(r.s_contact - flat.s_contact) > 1e-3
    scene = solver.scene(obj)

    def index_at(s):
        return tilted.link_poses(tilted.angles_from_folds({f: (s if f == "index" else 0.0) for f in tilted.config.finger_names}))

    scene.place(index_at(r.s_contact))
    assert 0.0 <= scene.link_distance(r.first_link) <= solver.gap_tol
    scene.place(index_at(r.s_contact - 1e-4))
    for link in solver.fingers["index"].links:
        assert scene.link_distance(link) > 0.0


def test_planar_chain_states_why_it_declines(hand_config):
    tree = HandTree.from_config(hand_config)
    f = hand_config.finger("middle")
    ok = planar_chain(tree, f.link_names, f.joint_per_fold, f.tip_frame)
    assert isinstance(ok, PlanarChain)
    assert "moved by no joint" in planar_chain(tree, ["middle_nowhere"], [1.0])
    j = tree.joints["middle_distal"]
    tree.joints["middle_distal"] = type(j)(j.name, j.parent, j.child, j.p, (0.0, 1.0, 0.0, 0.0), j.axis, j.kind)
    assert "fixed rotation" in planar_chain(tree, f.link_names, f.joint_per_fold, f.tip_frame)
    tree.joints["middle_distal"] = type(j)(j.name, j.parent, j.child, j.p, j.q, j.axis, "prismatic")
    assert "prismatic" in planar_chain(tree, f.link_names, f.joint_per_fold, f.tip_frame)


def test_bad_urdf_is_one_readable_error():
    with pytest.raises(UrdfError, match="not valid XML"):
        HandTree.from_urdf("<robot")
    with pytest.raises(UrdfError, match="exactly one root"):
        HandTree.from_urdf('<robot name="r"><link name="a"/><link name="b"/></robot>')
    with pytest.raises(UrdfError, match="numeric radius"):
        HandTree.from_urdf('<robot name="r"><link name="a"><collision><geometry><sphere/></geometry></collision></link></robot>')
    with pytest.raises(UrdfError, match="unsupported collision geometry"):
        HandTree.from_urdf('<robot name="r"><link name="a"><collision><geometry><cone/></geometry></collision></link></robot>')


def test_the_plane_kinematics_fabrik_uses_is_the_planar_chains(hand_config):
    """FABRIK's forward kinematics in the finger plane (hand.chain.plane_*) mapped back to the palm is
    the planar chain's own: every joint origin (origins_at) and the tip (tip_position), 1e-15 m."""
    chains = HandTree.from_config(hand_config).finger_chains(hand_config)
    rng = np.random.default_rng(3)
    checked = 0
    for finger, chain in chains.items():
        assert isinstance(chain, PlanarChain), finger
        ex, ew, _w, L = chain.plane()
        TH = rng.uniform(-0.3, 1.6, (20, chain.n))
        U, W = plane_tips(np.asarray(L), TH)
        for i, th in enumerate(TH):
            pu, pw = plane_points(L, th)
            palm = [tuple(chain.o0[j] + u * ex[j] + w * ew[j] for j in range(3)) for u, w in zip(pu, pw)]
            origins, _phi = chain.origins_at(th, chain.n - 1)
            np.testing.assert_allclose(palm[:-1], origins, atol=1e-15)
            np.testing.assert_allclose(palm[-1], chain.tip_position(th), atol=1e-15)
            assert plane_tip(L, th) == pytest.approx((pu[-1], pw[-1]), abs=1e-16)
            assert (U[i], W[i]) == pytest.approx((pu[-1], pw[-1]), abs=1e-16)
            cu, sw = plane_links(L, th)
            np.testing.assert_allclose(np.cumsum(cu), pu[1:], atol=1e-16)
            np.testing.assert_allclose(np.cumsum(sw), pw[1:], atol=1e-16)
            checked += 1
    assert checked == 20 * len(chains) >= 100
