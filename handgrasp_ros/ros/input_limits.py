"""Bounds the nodes put on what a message may ask of them (hostile or broken input, issue 18).

A message outside one of these bounds is refused with the reason (logged once per kind,
counted, dropped; the node keeps its last good state). Each bound is far outside what the
hand can physically produce or use, so no valid input is refused:

=============================  ==========  ====================================================
bound                          value       why
=============================  ==========  ====================================================
:data:`MAX_CONTACTS`           64          a contact cloud's points: 16 links x a few contacts
                                           per link; the grasp analysis' matrices grow with
                                           the number of contacts (G is 6 x 3k, the cone rows
                                           m k x 3k), so a 100,000-point cloud is refused
                                           before anything is built from it
:data:`WORKSPACE_RADIUS_M`     1.0 m       an object pose's translation (palm frame) and a
                                           contact point: the hand reaches ~0.2 m from the palm
:data:`MAX_CONTACT_DEPTH_M`    0.5 m       a contact's penetration depth: finite, >= 0 and less
                                           than the hand's size
:data:`MAX_OBJECT_EXTENT_M`    10.0 m      a received mesh's vertex coordinates (object frame)
``max_mesh_triangles``         20,000      parameter of every node that takes ``/grasp/object``
(:data:`MAX_MESH_TRIANGLES`)               (default); a larger mesh is refused with the reason
                                           (checked before the mesh is converted), the old
                                           object keeps serving. The YCB meshes have 15,728.
                                           contact_node's first-contact search runs on its
                                           worker thread and grows faster than linearly
                                           with the triangles (a closed cylinder, load ~3 on 2
                                           cores: 5,000 in 0.4 s, 20,000 in 4.3 s, 50,000 in
                                           35 s), so the bound keeps a stall to seconds.
=============================  ==========  ====================================================
"""

from __future__ import annotations

#: Most points a ``/grasp/contacts`` cloud may hold.
MAX_CONTACTS = 64
#: An object pose or a contact point farther than this from the palm origin is refused, m.
WORKSPACE_RADIUS_M = 1.0
#: Largest penetration depth a contact may report, m.
MAX_CONTACT_DEPTH_M = 0.5
#: Largest absolute vertex coordinate of a received mesh (object frame), m.
MAX_OBJECT_EXTENT_M = 10.0
#: Default of the ``max_mesh_triangles`` parameter.
MAX_MESH_TRIANGLES = 20_000
