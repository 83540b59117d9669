header:
  stamp: {sec: 1797406103, nanosec: 648866560}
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
data: [237, 153, 38, 60, 41, 92, 15, 61, 231, 231, 129, 189, 109, 196, 126, 63, 148, 109, 221, 34, 54, 189, 200, 61, 0, 0,
  0, 0, 2, 0, 0, 0, 130, 0, 0, 0, 0, 0, 0, 0, 115, 118, 162, 61, 213, 120, 233, 60, 183, 202, 89, 189, 190, 20, 123, 191,
  159, 92, 92, 163, 194, 197, 71, 190, 1, 0, 0, 0, 5, 0, 0, 0, 6, 0, 0, 0, 0, 0, 0, 0, 115, 118, 162, 61, 227, 165, 27, 60,
  183, 202, 89, 189, 190, 20, 123, 191, 159, 92, 92, 163, 194, 197, 71, 190, 2, 0, 0, 0, 8, 0, 0, 0, 6, 0, 0, 0, 0, 0, 0,
  0, 115, 118, 162, 61, 227, 165, 27, 188, 183, 202, 89, 189, 190, 20, 123, 191, 159, 92, 92, 163, 194, 197, 71, 190, 3, 0,
  0, 0, 11, 0, 0, 0, 6, 0, 0, 0, 0, 0, 0, 0, 73, 96, 155, 61, 213, 120, 233, 188, 57, 46, 50, 189, 152, 197, 97, 191, 116,
  29, 5, 164, 234, 90, 241, 190, 4, 0, 0, 0, 14, 0, 0, 0, 18, 0, 0, 0, 0, 0, 0, 0]
is_dense: true
