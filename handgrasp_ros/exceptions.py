"""Specific error types of the core.

Every error carries a message a person can act on: it names the field, file or
quantity at fault. CLIs print ``str(error)`` as one line and exit non-zero;
nodes log it once, count it and drop the offending message.
"""


class HandgraspError(Exception):
    """Base class of every error the core raises on bad input."""


class ConfigError(HandgraspError):
    """The hand description (YAML) is missing a field or holds a bad value."""


class UrdfError(HandgraspError):
    """A URDF cannot be generated or loaded."""


class CableInputError(HandgraspError):
    """A wrist angle or cable excursion is not finite or outside its physical range."""


class JointStateError(HandgraspError):
    """A joint-state vector has unknown names, a wrong length or non-finite values."""


class ObjectError(HandgraspError):
    """An object description or mesh file cannot be turned into a graspable object."""


class ContactError(HandgraspError):
    """A contact query is ill-posed (e.g. a finger already inside the object at s = 0)."""


class GraspInputError(HandgraspError):
    """A grasp analysis was given malformed contacts, masses or directions."""


class BagError(HandgraspError):
    """A bag cannot be written or read: missing, truncated, corrupt, or an unknown message type."""


class PlanningError(HandgraspError):
    """A grasp plan was asked with a bad budget, option or perturbation."""


class StudyError(HandgraspError):
    """A design study that cannot run: bad variants, objects, engine or output folder."""


class SimulationError(HandgraspError):
    """A grasp that cannot be simulated (a link or object kind the simulator does not model, a bad option)."""


class SettingsError(GraspInputError):
    """A grasp setting (friction, contact model, cone, gravity, cable limit, fold) out of its
    range: names the field, option or parameter (:mod:`handgrasp_ros.settings`)."""
