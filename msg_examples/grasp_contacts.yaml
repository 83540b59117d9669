header:
  stamp: {sec: 1797404647, nanosec: 816661835}
  frame_id: palm
height: 1
width: 5
fields:
- {name: x, offset: 0, datatype: 7, count: 1}
- {name: y, offset: 4, datatype: 7, count: 1}
- {name: z, offset: 8, datatype: 7, count: 1}
- {name: normal_x, offset: 12, datatype: 7, count: 1}
- {name: normal_y, offset: 16, datatype: 7, count: 1}
- {name: normal_z, offset: 20, datatype: 7, count: 1}
- {name: finger, offset: 24, datatype: 5, count: 1}
- {name: link, offset: 28, datatype: 5, count: 1}
- {name: face, offset: 32, datatype: 5, count: 1}
- {name: depth, offset: 36, datatype: 7, count: 1}
is_bigendian: false
point_step: 40
row_step: 200
data: [95, 10, 19, 61, 41, 92, 15, 61, 188, 81, 146, 189, 49, 219, 84, 63, 99, 226, 28, 36, 218, 57, 14, 63, 0, 0, 0, 0, 2,
  0, 0, 0, 150, 0, 0, 0, 0, 0, 0, 0, 227, 232, 166, 61, 213, 120, 233, 60, 154, 30, 173, 188, 234, 90, 241, 190, 110, 10,
  121, 164, 152, 197, 97, 191, 1, 0, 0, 0, 4, 0, 0, 0, 42, 0, 0, 0, 0, 0, 0, 0, 227, 232, 166, 61, 227, 165, 27, 60, 154,
  30, 173, 188, 234, 90, 241, 190, 110, 10, 121, 164, 152, 197, 97, 191, 2, 0, 0, 0, 7, 0, 0, 0, 42, 0, 0, 0, 0, 0, 0, 0,
  227, 232, 166, 61, 227, 165, 27, 188, 154, 30, 173, 188, 234, 90, 241, 190, 110, 10, 121, 164, 152, 197, 97, 191, 3, 0,
  0, 0, 10, 0, 0, 0, 42, 0, 0, 0, 0, 0, 0, 0, 122, 241, 172, 61, 213, 120, 233, 188, 197, 149, 187, 188, 218, 57, 14, 191,
  67, 203, 106, 164, 49, 219, 84, 191, 4, 0, 0, 0, 14, 0, 0, 0, 38, 0, 0, 0, 0, 0, 0, 0]
is_dense: true
