rosbag2_bagfile_information:
  compression_format: ''
  compression_mode: ''
  custom_data: null
  duration:
    nanoseconds: 3170309001
  files:
  - duration:
      nanoseconds: 3170309001
    message_count: 4
    path: single_scan.mcap
    starting_time:
      nanoseconds_since_epoch: 1798071855987585978
  message_count: 4
  relative_file_paths:
  - single_scan.mcap
  ros_distro: rosbags
  starting_time:
    nanoseconds_since_epoch: 1798071855987585978
  storage_identifier: mcap
  topics_with_message_count:
  - message_count: 2
    topic_metadata:
      name: /scan_region/_action/feedback
      offered_qos_profiles: "- avoid_ros_namespace_conventions: false\n  deadline:
        {nsec: 854775807, sec: 9223372036}\n  depth: 0\n  durability: 2\n  history:
        3\n  lifespan: {nsec: 854775807, sec: 9223372036}\n  liveliness: 1\n  liveliness_lease_duration:
        {nsec: 854775807, sec: 9223372036}\n  reliability: 1"
      serialization_format: cdr
      type: retrieval_msgs/action/ScanRegion_FeedbackMessage
      type_description_hash: 
        RIHS01_774b1e40e8849dd7a36d63808c391498b472255b76107d4c3bda8f3086fed72f
  - message_count: 1
    topic_metadata:
      name: /scene_sim/ground_truth
      offered_qos_profiles: "- avoid_ros_namespace_conventions: false\n  deadline:
        {nsec: 854775807, sec: 9223372036}\n  depth: 0\n  durability: 1\n  history:
        3\n  lifespan: {nsec: 854775807, sec: 9223372036}\n  liveliness: 1\n  liveliness_lease_duration:
        {nsec: 854775807, sec: 9223372036}\n  reliability: 1"
      serialization_format: cdr
      type: retrieval_msgs/msg/SceneObjects
      type_description_hash: 
        RIHS01_0d7dcf7f50b85c7bace8bce0a0a51b6ea447f3bbf33c8d8391cc432bed9dc2d9
  - message_count: 1
    topic_metadata:
      name: /subscan_sets
      offered_qos_profiles: "- avoid_ros_namespace_conventions: false\n  deadline:
        {nsec: 854775807, sec: 9223372036}\n  depth: 0\n  durability: 1\n  history:
        3\n  lifespan: {nsec: 854775807, sec: 9223372036}\n  liveliness: 1\n  liveliness_lease_duration:
        {nsec: 854775807, sec: 9223372036}\n  reliability: 1"
      serialization_format: cdr
      type: retrieval_msgs/msg/SubscanSet
      type_description_hash: 
        RIHS01_714977351b210da7a10b7a942ab46ba5186d2ad194653aefc2318198ef544199
  version: 8
