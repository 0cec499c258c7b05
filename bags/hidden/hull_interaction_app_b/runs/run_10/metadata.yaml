rosbag2_bagfile_information:
  version: 9
  storage_identifier: mcap
  duration:
    nanoseconds: 30000000000
  starting_time:
    nanoseconds_since_epoch: 1765036000000050000
  message_count: 903
  topics_with_message_count:
  - topic_metadata:
      name: /qualisys/pose
      type: dp_msgs/msg/MocapPose
      serialization_format: cdr
      offered_qos_profiles:
      - history: keep_last
        depth: 200
        reliability: reliable
        durability: volatile
        deadline:
          sec: 9223372036
          nsec: 854775807
        lifespan:
          sec: 9223372036
          nsec: 854775807
        liveliness: automatic
        liveliness_lease_duration:
          sec: 9223372036
          nsec: 854775807
        avoid_ros_namespace_conventions: false
      type_description_hash: ''
    message_count: 301
  - topic_metadata:
      name: /acs/feedback
      type: dp_msgs/msg/ActuatorFeedback
      serialization_format: cdr
      offered_qos_profiles:
      - history: keep_last
        depth: 200
        reliability: reliable
        durability: volatile
        deadline:
          sec: 9223372036
          nsec: 854775807
        lifespan:
          sec: 9223372036
          nsec: 854775807
        liveliness: automatic
        liveliness_lease_duration:
          sec: 9223372036
          nsec: 854775807
        avoid_ros_namespace_conventions: false
      type_description_hash: ''
    message_count: 301
  - topic_metadata:
      name: /acs/setpoints
      type: dp_msgs/msg/ActuatorSetpoints
      serialization_format: cdr
      offered_qos_profiles:
      - history: keep_last
        depth: 200
        reliability: reliable
        durability: volatile
        deadline:
          sec: 9223372036
          nsec: 854775807
        lifespan:
          sec: 9223372036
          nsec: 854775807
        liveliness: automatic
        liveliness_lease_duration:
          sec: 9223372036
          nsec: 854775807
        avoid_ros_namespace_conventions: false
      type_description_hash: ''
    message_count: 301
  compression_format: ''
  compression_mode: ''
  relative_file_paths:
  - run_10_0.mcap
  files:
  - path: run_10_0.mcap
    starting_time:
      nanoseconds_since_epoch: 1765036000000050000
    duration:
      nanoseconds: 30000000000
    message_count: 903
  custom_data: {}
  ros_distro: jazzy
