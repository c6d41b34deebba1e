rosbag2_bagfile_information:
  compression_format: ''
  compression_mode: ''
  custom_data: null
  duration:
    nanoseconds: 6408902645
  files:
  - duration:
      nanoseconds: 6408902645
    message_count: 3
    path: cluster_scene.mcap
    starting_time:
      nanoseconds_since_epoch: 1798071661190407090
  message_count: 3
  relative_file_paths:
  - cluster_scene.mcap
  ros_distro: rosbags
  starting_time:
    nanoseconds_since_epoch: 1798071661190407090
  storage_identifier: mcap
  topics_with_message_count:
  - message_count: 1
    topic_metadata:
      name: /grasp_plan
      offered_qos_profiles: "- avoid_ros_namespace_conventions: false\n  deadline:
        {nsec: 854775807, sec: 9223372036}\n  depth: 0\n  durability: 1\n  history:
        3\n  lifespan: {nsec: 854775807, sec: 9223372036}\n  liveliness: 1\n  liveliness_lease_duration:
        {nsec: 854775807, sec: 9223372036}\n  reliability: 1"
      serialization_format: cdr
      type: retrieval_msgs/msg/GraspPlan
      type_description_hash: 
        RIHS01_23e43f437ef75b703e22c0246a5c1a8aba493022f00169ad356889e446f68a91
  - message_count: 1
    topic_metadata:
      name: /scene_objects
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
      name: /scene_sim/ground_truth
      offered_qos_profiles: "- avoid_ros_namespace_conventions: false\n  deadline:
        {nsec: 854775807, sec: 9223372036}\n  depth: 0\n  durability: 1\n  history:
        3\n  lifespan: {nsec: 854775807, sec: 9223372036}\n  liveliness: 1\n  liveliness_lease_duration:
        {nsec: 854775807, sec: 9223372036}\n  reliability: 1"
      serialization_format: cdr
      type: retrieval_msgs/msg/SceneObjects
      type_description_hash: 
        RIHS01_0d7dcf7f50b85c7bace8bce0a0a51b6ea447f3bbf33c8d8391cc432bed9dc2d9
  version: 8
