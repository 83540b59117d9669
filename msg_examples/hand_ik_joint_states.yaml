header:
  stamp: {sec: 1798185171, nanosec: 754245129}
  frame_id: ''
name: [index_mcp, index_pip, index_dip]
position: [0.0004927779387778886, 0.01558021360271597, 1.7220621051509193]
velocity: []
effort: []
