"""The finger as printed: the tendon model reproduces Hwang 2025's cam, and a tendon finger wraps."""

from __future__ import annotations

import math

import numpy as np
import pytest
import yaml

from handgrasp_ros.contacts.closure import GAP_TOL
from handgrasp_ros.contacts.search import close_hand
from handgrasp_ros.contacts.wrapping import wrap_finger
from handgrasp_ros.exceptions import ConfigError
from handgrasp_ros.hand.config import load_hand_config
from handgrasp_ros.hand.tendon import RETURN_TENSION_N
from handgrasp_ros.kinematics.model import HandKinematics
from handgrasp_ros.objects.spec import load_object
from handgrasp_ros.resources import default_hand_config


@pytest.fixture(scope="module")
def kin():
    return HandKinematics()


def test_free_closing_is_the_cam_and_the_full_fold_pulls_the_cable_excursion(kin):
    """theta_j = (r_j / k_j) T on the free finger: the cam ratios (0.75, 0.70) to 1e-9 at every
    excursion, s = x / x_full, and the full fold at the full excursion and the return tension."""
    for f in kin.config.fingers:
        t = f.tendon
        a = f.joint_per_fold
        for frac in (0.0, 0.1, 0.37, 0.9, 1.0):
            x = frac * f.cable_excursion
            theta = t.free_angles(t.free_tension(x))
            np.testing.assert_allclose(theta, frac * a, rtol=1e-12, atol=1e-15)
            assert t.excursion(theta) == pytest.approx(x, rel=1e-12, abs=1e-15)
        ratios = f.cam_multipliers
        got = t.compliance[1:] / t.compliance[:-1]
        np.testing.assert_allclose(got, ratios, rtol=1e-9)
        if f.name != "thumb":
            assert got == pytest.approx([0.75, 0.70], rel=1e-9)
        assert t.free_tension(f.cable_excursion) == pytest.approx(RETURN_TENSION_N, rel=1e-12)
        # each free joint balances its own torque: r_j T = k_j theta_j
        T = 1.3
        assert t.joint_torques(t.free_angles(T), T) == pytest.approx(np.zeros(f.n_joints), abs=1e-15)


def _hand_file(tmp_path, tendon: dict):
    data = yaml.safe_load(default_hand_config().read_text())
    data["fingers"]["index"]["tendon"] = tendon
    p = tmp_path / "hand.yaml"
    p.write_text(yaml.safe_dump(data))
    return p


def test_a_hand_file_tendon_is_checked_against_the_cam(tmp_path, kin):
    good = kin.config.finger("index").tendon
    # the same tendon written out loads, and so does one given by its moment arms alone
    c = load_hand_config(_hand_file(tmp_path, {"moment_arms": list(good.moment_arms_m),
                                               "stiffness": list(good.stiffness_Nm_per_rad)}))
    assert c.finger("index").tendon == good
    c = load_hand_config(_hand_file(tmp_path, {"moment_arms": list(good.moment_arms_m)}))
    np.testing.assert_allclose(c.finger("index").tendon.stiffness_Nm_per_rad, good.stiffness_Nm_per_rad, rtol=1e-12)
    # equal stiffness cannot turn the DIP 0.70 times the PIP: one line naming the field
    with pytest.raises(ConfigError) as e:
        load_hand_config(_hand_file(tmp_path, {"moment_arms": list(good.moment_arms_m), "stiffness": [0.01, 0.01, 0.01]}))
    msg = str(e.value)
    assert "fingers.index.tendon.stiffness" in msg and "\n" not in msg and "0.75" in msg
    # moment arms that pull more cable than the finger's excursion
    with pytest.raises(ConfigError, match=r"fingers\.index\.tendon\.moment_arms.*cable_excursion"):
        load_hand_config(_hand_file(tmp_path, {"moment_arms": [0.01, 0.01, 0.01]}))
    with pytest.raises(ConfigError, match=r"fingers\.index\.tendon\.spring"):
        load_hand_config(_hand_file(tmp_path, {"spring": [1, 2, 3]}))


def _rod_against_the_proximal_link(kin, radius=0.02, at_mcp=0.3):
    """A cylinder across the index finger (axis along the palm's y, the finger's joint axes), just
    below where the proximal link's middle is at MCP ``at_mcp`` (0 for the other joints)."""
    cfg = kin.config.finger("index")

    def mid(m):
        P = kin.link_poses(_angles(kin, {"index_mcp": m}))
        return 0.5 * (P["index_proximal"][:3, 3] + P["index_middle"][:3, 3])

    n = (mid(at_mcp + 1e-6) - mid(at_mcp)) / 1e-6
    n /= np.linalg.norm(n)
    c = mid(at_mcp) + n * (radius + cfg.link_radii[0])
    obj = load_object({"shape": "cylinder", "radius": radius, "length": 0.014, "mass": 0.05,
                       "position": [float(v) for v in c], "orientation_rpy": [math.pi / 2, 0.0, 0.0]})
    return obj, c


def _angles(kin, values: dict) -> np.ndarray:
    """Suite-order angles with ``values`` by joint name, 0 elsewhere."""
    return kin.angles_from_named(list(values), list(values.values()), require_all=False)


def _axis_gap(kin, angles: np.ndarray, link: str, centre: np.ndarray, radius: float) -> float:
    """Independent of the contact code: the distance from the link's capsule axis (its frame's x
    axis, 0..length, Pinocchio's forward kinematics) to the rod's axis (along y through
    ``centre``), minus both radii."""
    cfg = kin.config.finger("index")
    k = cfg.link_names.index(link)
    T = kin.link_poses(angles)[link]
    a, b = T[:3, 3], T[:3, 3] + T[:3, 0] * cfg.link_lengths[k]
    a2, b2, c2 = a[[0, 2]], b[[0, 2]], centre[[0, 2]]  # the planar problem: both axes across y
    u = np.clip(np.dot(c2 - a2, b2 - a2) / np.dot(b2 - a2, b2 - a2), 0.0, 1.0)
    return float(np.linalg.norm(a2 + u * (b2 - a2) - c2)) - radius - cfg.link_radii[k]


def test_a_rod_against_the_proximal_link_is_wrapped_by_the_links_beyond_it(kin):
    radius = 0.02
    obj, centre = _rod_against_the_proximal_link(kin, radius)
    cfg = kin.config.finger("index")
    coupled = close_hand(kin, obj).results["index"]
    assert coupled.first_link == "index_proximal"  # the cam finger stops there, all of it
    w = wrap_finger(kin, obj, "index")
    assert [(e.what, e.name) for e in w.events] == [("touches", "index_proximal"), ("touches", "index_distal")]
    assert w.touching == ("index_proximal", "index_distal")
    # the proximal link stopped where the cam finger's first contact is (the same free path)
    assert w.angles[0] == pytest.approx(coupled.s_contact * cfg.joint_per_fold[0], abs=1e-4)
    # beyond it the free joints kept curling in their tendon ratio: theta_dip / theta_pip = r/k ratio = 0.70
    assert w.angles[2] / w.angles[1] == pytest.approx(0.70, rel=1e-9)
    assert w.angles[1] > 2 * coupled.s_contact * cfg.joint_per_fold[1]
    # independent geometry: proximal and distal touch the rod within the tolerance, the middle does not
    q = _angles(kin, dict(zip(cfg.joint_names, w.angles)))
    for link in ("index_proximal", "index_distal"):
        assert -2 * GAP_TOL <= _axis_gap(kin, q, link, centre, radius) <= 2 * GAP_TOL, link
    assert _axis_gap(kin, q, "index_middle", centre, radius) > 1e-3
    assert {c.link for c in w.contacts} == {"index_proximal", "index_distal"}
    # the tendon pulled no more than the finger's excursion, and the tension is the free joints' balance
    assert w.excursion_m <= cfg.cable_excursion + 1e-12
    assert cfg.tendon.excursion(w.angles) == pytest.approx(w.excursion_m, rel=1e-9)
    assert w.tension_N == pytest.approx(w.angles[2] / cfg.tendon.compliance[2], rel=1e-9)


def test_a_free_tendon_finger_closes_fully_and_stops_at_its_limits(kin):
    far = load_object({"shape": "sphere", "radius": 0.01, "mass": 0.01, "position": [0.3, 0.0, 0.0]})
    w = wrap_finger(kin, far, "index")
    cfg = kin.config.finger("index")
    assert w.touching == () and w.events == ()
    np.testing.assert_allclose(w.angles, cfg.joint_per_fold, rtol=1e-9)  # s = 1, the cam's full fold
    assert w.tension_N == pytest.approx(RETURN_TENSION_N, rel=1e-9)


def _tendon_kin(tmp_path) -> HandKinematics:
    data = yaml.safe_load(default_hand_config().read_text())
    data["finger_model"] = "tendon"
    p = tmp_path / "tendon_hand.yaml"
    p.write_text(yaml.safe_dump(data))
    return HandKinematics(load_hand_config(p))


def test_finger_model_is_a_hand_config_field(tmp_path, kin):
    assert kin.config.finger_model == "coupled"  # the Raptor's shipped file: Hwang 2025's cam
    assert _tendon_kin(tmp_path).config.finger_model == "tendon"
    data = yaml.safe_load(default_hand_config().read_text())
    data["finger_model"] = "wrapped"
    p = tmp_path / "bad.yaml"
    p.write_text(yaml.safe_dump(data))
    with pytest.raises(ConfigError) as e:
        load_hand_config(p)
    assert "field 'finger_model' must be one of coupled, tendon, got 'wrapped'" in str(e.value) and "\n" not in str(e.value)


def test_a_tendon_hand_is_judged_on_the_wrapped_contacts_each_joint_balancing_its_own_torque(tmp_path, kin):
    """evaluate_grasp with finger_model tendon: the rod is wrapped (the coupled hand touches it
    with the proximal link only), and the produced verdict's compliant grasp has a coordinate per
    joint of each touching finger, moved by ``r_j T - k_j theta_j`` (the tendon and its cord at the
    wrapped angles), each contact's column its velocity per radian of that joint, from Pinocchio's
    Jacobians (independent of the suite's planar chains). The statics of such a system are the
    closed forms of tests/test_produced_forces.py."""
    from handgrasp_ros.evaluation import evaluate_grasp
    from handgrasp_ros.holding import compliant_grasp
    from handgrasp_ros.settings import GraspSettings

    tk = _tendon_kin(tmp_path)
    obj, _ = _rod_against_the_proximal_link(kin, 0.02)
    settings = GraspSettings(gravity_direction=(0.0, -1.0, 0.0), stability="produced")
    coupled = evaluate_grasp(kin, obj, settings)
    tendon = evaluate_grasp(tk, obj, settings)
    index = lambda ev: {c.link for c in ev.result.contacts if c.finger == "index"}  # noqa: E731
    assert index(coupled) == {"index_proximal"}
    assert index(tendon) == {"index_proximal", "index_distal"}
    assert tendon.wrapping["index"].touching == ("index_proximal", "index_distal")
    # the wrist must pull on to where the distal link touched, beyond the proximal's first contact
    last = max(e.excursion_m for e in tendon.wrapping["index"].events) / tk.config.finger("index").cable_excursion
    assert tendon.closing_folds["index"] == pytest.approx(last, rel=1e-12) and last > tendon.folds["index"] + 0.05
    assert coupled.closing_folds == coupled.folds
    np.testing.assert_allclose(tendon.angles[tk.cable.finger_slice("index")], tendon.wrapping["index"].angles)
    assert tendon.result.holding is not None and tendon.result.stability == "produced"

    grasp, every = compliant_grasp(tk, obj, tendon.angles, tendon.result, settings.mu)
    touching = {c.finger for c in every if c.finger != "palm"}
    want_names = [j for f in tk.config.fingers if f.name in touching for j in f.joint_names]
    assert list(grasp.names) == want_names and "index_pip" in grasp.names
    T = 7.0
    for q, name in enumerate(grasp.names):
        f = tk.config.finger(grasp.fingers[q])
        j = f.joint_names.index(name)
        theta = tendon.angles[tk.joint_names.index(name)]
        assert grasp.per_tension[q] * T - grasp.preload[q] == pytest.approx(
            f.tendon.moment_arms_m[j] * T - f.tendon.stiffness_Nm_per_rad[j] * theta, rel=1e-12)
        assert grasp.stiffness[q] == f.tendon.stiffness_Nm_per_rad[j]
        col = tk.joint_names.index(name)
        for c, contact in enumerate(every):
            want = tk.point_jacobian(contact.link, contact.point, tendon.angles)[:, col] \
                if contact.link != "palm" else np.zeros(3)
            np.testing.assert_allclose(grasp.B[c, :, q], want, atol=1e-12)


def test_the_dynamic_check_of_a_tendon_hand_closes_a_free_finger_along_the_cam(tmp_path):
    """MuJoCo's tendon finger (fixed tendon of moment arms r_j, joint springs k_j): with nothing
    to touch it settles at theta_j = r_j T / k_j, the cam."""
    import mujoco

    from handgrasp_ros.simulation.mjcf import SimOptions, build_model

    tk = _tendon_kin(tmp_path)
    far = load_object({"shape": "sphere", "radius": 0.01, "mass": 0.01, "position": [0.0, 0.0, 0.5]})
    sim = build_model(tk, far, SimOptions(gravity_direction=(0.0, -1.0, 0.0)))
    m, d = sim.model, mujoco.MjData(sim.model)
    assert m.neq == 1  # the weld that holds the object; no joint coupling
    T = 1.2
    d.ctrl[:] = T
    mujoco.mj_step(m, d, nstep=4000)
    for f in tk.config.fingers:
        q = [d.qpos[m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n)]] for n in f.joint_names]
        np.testing.assert_allclose(q, f.tendon.free_angles(T), atol=1e-3)  # gravity bends the links ~5e-4 rad


def test_the_closing_path_read_at_any_pull_is_the_closing_to_that_pull(kin):
    """WrapResult.angles_at / contacts_at (what contact_node publishes per joint state) equal a
    closing run only that far (wrap_finger with that fold): the cam before the first contact,
    the wrapped angles after."""
    obj, _ = _rod_against_the_proximal_link(kin, 0.02)
    cfg = kin.config.finger("index")
    full = wrap_finger(kin, obj, "index")
    touches = [e.excursion_m / cfg.cable_excursion for e in full.events]
    assert len(touches) == 2
    folds = [0.5 * touches[0], touches[0] + 1e-3, 0.5 * (touches[0] + touches[1]), touches[1] + 1e-3, 1.0]
    for s in folds:
        part = wrap_finger(kin, obj, "index", fold=s)
        x = s * cfg.cable_excursion
        np.testing.assert_allclose(full.angles_at(x, cfg.tendon), part.angles, atol=1e-9)
        assert {c.link for c in full.contacts_at(x)} == {c.link for c in part.contacts}
    np.testing.assert_allclose(full.angles_at(0.5 * touches[0] * cfg.cable_excursion, cfg.tendon),
                               0.5 * touches[0] * np.asarray(cfg.joint_per_fold), rtol=1e-9)


def test_a_tendon_hand_urdf_has_independent_joints(tmp_path, kin):
    """With finger_model tendon no joint mimics another (robot_state_publisher would overwrite the
    wrapped angles), and Pinocchio's model has every joint: FK follows angles off the cam."""
    from handgrasp_ros.hand.urdf import generate_urdf

    tk = _tendon_kin(tmp_path)
    urdf = generate_urdf(tk.config)
    assert "<mimic" not in urdf and generate_urdf(kin.config).count("<mimic") == 9
    assert urdf.count('type="revolute"') == 14
    q = tk.angles_from_folds(0.4)
    q[tk.joint_names.index("index_pip")] += 0.3  # off the cam
    assert not np.allclose(tk.fingertip_positions(q)[1], tk.fingertip_positions(tk.angles_from_folds(0.4))[1])
    np.testing.assert_allclose(tk.fingertip_positions(q), kin.fingertip_positions(q), atol=1e-12)


def test_links_that_touch_at_the_same_pull_are_one_event_of_the_closing(kin):
    """A rod where the index's middle link touches first with its proximal link within the
    tolerance at the same pull (x 0.03 m, on the boundary between proximal-first and middle-first):
    both touch at the first contact's excursion, so the closing read just after it (what
    contact_node publishes) has both contacts, as a closing run only that far does."""
    cfg = kin.config.finger("index")
    rod = load_object({"shape": "cylinder", "radius": 0.02, "length": 0.1, "mass": 0.2,
                       "position": [0.03, 0.0, -0.033135757068179374], "orientation_rpy": [math.pi / 2, 0.0, 0.0]})
    full = wrap_finger(kin, rod, "index")
    first = [(e.name, e.excursion_m) for e in full.events[:2]]
    assert {n for n, _ in first} == {"index_proximal", "index_middle"} and first[0][1] == first[1][1]
    s = first[0][1] / cfg.cable_excursion + 1e-3
    part = wrap_finger(kin, rod, "index", fold=s)
    assert {c.link for c in full.contacts_at(s * cfg.cable_excursion)} == {c.link for c in part.contacts} \
        == {"index_proximal", "index_middle"}
