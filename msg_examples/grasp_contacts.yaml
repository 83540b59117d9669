header:
  stamp: {sec: 1798204708, nanosec: 314807058}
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
- {name: object_revision, offset: 40, datatype: 6, count: 1}
is_bigendian: false
point_step: 44
row_step: 220
data: [183, 239, 36, 60, 41, 92, 15, 61, 238, 158, 126, 189, 179, 130, 127, 63, 0, 0, 0, 128, 158, 42, 125, 61, 0, 0, 0, 0,
  2, 0, 0, 0, 255, 255, 255, 255, 0, 0, 0, 0, 0, 0, 0, 0, 171, 10, 163, 61, 213, 120, 233, 60, 113, 108, 96, 189, 26, 38,
  125, 191, 0, 0, 0, 128, 33, 103, 24, 190, 1, 0, 0, 0, 5, 0, 0, 0, 255, 255, 255, 255, 0, 0, 0, 0, 0, 0, 0, 0, 171, 10, 163,
  61, 227, 165, 27, 60, 113, 108, 96, 189, 26, 38, 125, 191, 0, 0, 0, 128, 33, 103, 24, 190, 2, 0, 0, 0, 8, 0, 0, 0, 255,
  255, 255, 255, 0, 0, 0, 0, 0, 0, 0, 0, 100, 159, 162, 61, 227, 165, 27, 188, 114, 115, 91, 189, 248, 166, 123, 191, 0, 0,
  0, 128, 248, 235, 59, 190, 3, 0, 0, 0, 11, 0, 0, 0, 255, 255, 255, 255, 0, 0, 0, 0, 0, 0, 0, 0, 209, 137, 155, 61, 213,
  120, 233, 188, 137, 202, 50, 189, 236, 89, 98, 191, 0, 0, 0, 128, 171, 44, 239, 190, 4, 0, 0, 0, 14, 0, 0, 0, 255, 255,
  255, 255, 0, 0, 0, 0, 0, 0, 0, 0]
is_dense: true
