"""The columns of a study dataset: name, Arrow type, unit and meaning (one row per kept candidate).

The verdict columns carry the names of ``/grasp/verdict``'s key-values (grasp_node's
``verdict_msg``: ``holds``, ``reason_code``, ``cone_decided``, ``solver``, ``pyramid_reason_code``,
``equilibrium``, ``force_closure``, ``force_closure_margin``, ``epsilon``, ``contacts``,
``cable_tension_N``, ``required_cable_tension_N``, ``cable_tension_ratio``, ``object``, ``mass_kg``,
``normal_force_<finger>_N``, ``cable_tension_<finger>_N``), so study rows join with recorded
bags by those names. Where a key-value reads ``nan`` (or is absent: a finger without contact),
the column is null. The verdict's ``solve_time_ms`` is left out: rows hold no machine-dependent
numbers, so the same inputs and seeds give the same rows on any engine.
"""

from __future__ import annotations

from dataclasses import dataclass

FINGERS: tuple[str, ...] = ("thumb", "index", "middle", "ring", "pinky")


@dataclass(frozen=True)
class Column:
    """One dataset column.

    Attributes:
        name: column name.
        type: Arrow type name: ``string``, ``bool``, ``int64``, ``float64``, ``list<string>``,
            ``list<list<float64>>``.
        unit: SI unit, ``1`` (dimensionless) or ``-`` (not a quantity).
        meaning: what it holds (frames: the palm frame of the variant's hand, REP 103).
    """

    name: str
    type: str
    unit: str
    meaning: str


def _finger_columns() -> list[Column]:
    out = []
    for f in FINGERS:
        out.append(Column(f"normal_force_{f}_N", "float64", "N",
                          f"{f}'s normal force |sum_c f_n,c n_c| of the min-norm solution (verdict key; "
                          f"grasp.finger_wrenches.finger_normal_forces); "
                          f"null when the {f} touches nothing"))
    for f in FINGERS:
        out.append(Column(f"cable_tension_{f}_N", "float64", "N",
                          f"{f}'s cable tension T_i = tau_s,i / (dx/ds)_i of the least-tension solution "
                          f"(verdict key); null when the {f} has no contact or the least-tension problem "
                          f"has no solution"))
    for f in FINGERS:
        out.append(Column(f"s_contact_{f}", "float64", "1",
                          f"fold s in [0, 1] at which the {f} first touches the object; null when it never does"))
    return out


#: Every column of a study row, in order.
COLUMNS: tuple[Column, ...] = (
    Column("task", "int64", "-", "index of the (variant, object) pair in the study: variant-major, object order"),
    Column("variant", "string", "-", "hand variant name (a key of the variants file)"),
    Column("scale", "float64", "1", "the variant's overall scale of the base hand's lengths"),
    Column("mu", "float64", "1", "Coulomb friction coefficient of the analysis (the variant's, else the study's)"),
    Column("full_fold_excursion_m", "float64", "m", "the variant's cable excursion for a full fold s = 0 -> 1 (dx/ds)"),
    Column("wrist_lever_arm_m", "float64", "m/rad", "the variant's cable excursion per radian of wrist flexion"),
    Column("object_spec", "string", "-", "the object as given to the study (handgrasp evaluate's object string)"),
    Column("object", "string", "-", "object name (verdict key)"),
    Column("kind", "string", "-", "object kind (cylinder, box, sphere, capsule, polyhedron, mesh)"),
    Column("mass_kg", "float64", "kg", "object mass (verdict key)"),
    Column("pair_seed", "int64", "-", "seed of the pair's plan: a hash of the study seed, the variant and the "
           "object (independent of the engine and of the chunk order)"),
    Column("rank", "int64", "-", "0-based rank of the candidate among the pair's kept ones (0: the plan's best)"),
    Column("evaluation_index", "int64", "-", "which evaluation of the plan's search found the candidate (0-based)"),
    Column("plan_holds", "bool", "-", "the pair's best candidate holds within the fatigue-free limit"),
    Column("plan_reason_code", "string", "-", "the plan's verdict: ok or why nothing holds (handgrasp plan's reason_code)"),
    Column("plan_evaluations", "int64", "-", "grasp evaluations of the pair's search"),
    Column("plan_robust_evaluations", "int64", "-", "grasp evaluations spent on the pair's hold probabilities"),
    Column("x_m", "float64", "m", "object frame origin, palm frame (handgrasp evaluate --position)"),
    Column("y_m", "float64", "m", "object frame origin, palm frame"),
    Column("z_m", "float64", "m", "object frame origin, palm frame"),
    Column("roll_rad", "float64", "rad", "object orientation, palm frame, URDF roll (handgrasp evaluate --rpy)"),
    Column("pitch_rad", "float64", "rad", "object orientation, URDF pitch"),
    Column("yaw_rad", "float64", "rad", "object orientation, URDF yaw"),
    Column("com_x_m", "float64", "m", "object centre of mass, palm frame"),
    Column("com_y_m", "float64", "m", "object centre of mass, palm frame"),
    Column("com_z_m", "float64", "m", "object centre of mass, palm frame"),
    Column("admissible", "bool", "-", "the object does not overlap the open hand (it can be presented)"),
    Column("holds_in_limit", "bool", "-", "holds with at least two contacts within the fatigue-free cable limit"),
    Column("level", "string", "-", "diagnostic level: OK (holds, force closure), WARN (holds only), ERROR"),
    Column("holds", "bool", "-", "equilibrium with every T_i >= 0 within the limit (verdict key; also true on a "
           "single contact, reason too_few_contacts)"),
    Column("reason_code", "string", "-", "verdict reason code (verdict key; 'error' when the evaluation failed)"),
    Column("reason", "string", "-", "the verdict's one-line reason (the DiagnosticStatus message)"),
    Column("cone_decided", "string", "-", "friction cone that decided the verdict: pyramid or exact (verdict key)"),
    Column("solver", "string", "-", "solver whose answer was used: nnls, osqp or clarabel (verdict key)"),
    Column("pyramid_reason_code", "string", "-", "what the friction pyramid alone said; empty when not confirmed "
           "on the exact cone (verdict key)"),
    Column("equilibrium", "bool", "-", "the min-norm force problem is feasible (verdict key)"),
    Column("force_closure", "bool", "-", "the contacts' primitive wrenches positively span R^6 (verdict key)"),
    Column("force_closure_margin", "float64", "1", "force-closure margin of the primitive wrenches (verdict key)"),
    Column("epsilon", "float64", "1", "Ferrari-Canny epsilon (radius of the largest origin ball in the wrench hull, "
           "torques over the object's characteristic length; verdict key); null when not computed"),
    Column("contacts", "int64", "-", "number of contacts (verdict key)"),
    Column("cable_tension_N", "float64", "N", "least total cable tension sum_i T_i when it holds (verdict key, "
           "= /grasp/cable_tension); null when it does not hold"),
    Column("required_cable_tension_N", "float64", "N", "least total cable tension of forces balancing gravity, even "
           "over the limit (verdict key); null when no such forces exist"),
    Column("cable_tension_ratio", "float64", "1", "total tension over the fatigue-free limit (verdict key); null "
           "without a least-tension solution"),
    Column("limit_N", "float64", "N", "fatigue-free cable limit = fatigue fraction x wearer's maximum cable force"),
    *_finger_columns(),
    Column("fold_at_contact", "float64", "1", "the fold the cable must reach for the grasp: the largest first-contact "
           "fold s of the fingers that touch (with tendon fingers the fold at which a finger's last link "
           "touched; 0 when only the palm touches); null without contact"),
    Column("wrist_angle_rad", "float64", "rad", "wrist flexion that commands fold_at_contact: "
           "s (dx/ds) / wrist_lever_arm; null without contact"),
    Column("wrist_angle_in_range", "bool", "-", "wrist_angle_rad lies within the variant's physical wrist range"),
    Column("hold_probability", "float64", "1", "fraction of perturbed presentations (pose and friction noise) that "
           "still hold within the limit; null when not computed for this candidate"),
    Column("worst_tension_N", "float64", "N", "largest total tension among the perturbed presentations that hold; null "
           "when none holds or not computed"),
    Column("contact_finger", "list<string>", "-", "per contact: finger (or palm)"),
    Column("contact_link", "list<string>", "-", "per contact: URDF link that touches"),
    Column("contact_point_m", "list<list<float64>>", "m", "per contact: point on the object surface, palm frame"),
    Column("contact_normal", "list<list<float64>>", "1", "per contact: unit inward surface normal, palm frame"),
    Column("contact_force_N", "list<list<float64>>", "N", "per contact: min-norm contact force on the object, palm "
           "frame; null when the min-norm problem has no solution"),
)

COLUMN_NAMES: tuple[str, ...] = tuple(c.name for c in COLUMNS)


def arrow_schema():
    """The pyarrow schema of :data:`COLUMNS`."""
    import pyarrow as pa

    types = {"string": pa.string(), "bool": pa.bool_(), "int64": pa.int64(), "float64": pa.float64(),
             "list<string>": pa.list_(pa.string()), "list<list<float64>>": pa.list_(pa.list_(pa.float64()))}
    return pa.schema([pa.field(c.name, types[c.type]) for c in COLUMNS])


__all__ = ["COLUMNS", "COLUMN_NAMES", "Column", "FINGERS", "arrow_schema"]
