rosbag2_bagfile_information:
  compression_format: ''
  compression_mode: ''
  custom_data: null
  duration:
    nanoseconds: 1999890893
  files:
  - duration:
      nanoseconds: 1999890893
    message_count: 201
    path: wrist_ramp.mcap
    starting_time:
      nanoseconds_since_epoch: 1798204706314653821
  message_count: 201
  relative_file_paths:
  - wrist_ramp.mcap
  ros_distro: rosbags
  starting_time:
    nanoseconds_since_epoch: 1798204706314653821
  storage_identifier: mcap
  topics_with_message_count:
  - message_count: 201
    topic_metadata:
      name: /hand/wrist_angle
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 0
          sec: 0
        depth: 0
        durability: volatile
        history: unknown
        lifespan:
          nsec: 0
          sec: 0
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 0
          sec: 0
        reliability: reliable
      serialization_format: cdr
      type: std_msgs/msg/Float64
      type_description_hash: 
        RIHS01_705ba9c3d1a09df43737eb67095534de36fd426c0587779bda2bc51fe790182a
  version: 9
