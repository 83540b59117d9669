header:
  stamp: {sec: 1798204709, nanosec: 314971247}
  frame_id: ''
name: [index_mcp, index_pip, index_dip]
position: [0.0004927779387778886, 0.01558021360271597, 1.7220621051509193]
velocity: []
effort: []
