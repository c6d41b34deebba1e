rosbag2_bagfile_information:
  compression_format: ''
  compression_mode: ''
  custom_data: null
  duration:
    nanoseconds: 9556973356
  files:
  - duration:
      nanoseconds: 9556973356
    message_count: 4
    path: cluster_scene.mcap
    starting_time:
      nanoseconds_since_epoch: 1797312911756983132
  message_count: 4
  relative_file_paths:
  - cluster_scene.mcap
  ros_distro: rosbags
  starting_time:
    nanoseconds_since_epoch: 1797312911756983132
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
        RIHS01_e979be1c7cccb748e53d702fbab8ae7d62339f6944949392cf58e174b9c9e682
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
        RIHS01_678b17567b6a21500b619286707a9c3390b3df88bf5eafe95b21bd61107e6e06
  - message_count: 2
    topic_metadata:
      name: /scene_sim/ground_truth
      offered_qos_profiles: "- avoid_ros_namespace_conventions: false\n  deadline:
        {nsec: 854775807, sec: 9223372036}\n  depth: 0\n  durability: 1\n  history:
        3\n  lifespan: {nsec: 854775807, sec: 9223372036}\n  liveliness: 1\n  liveliness_lease_duration:
        {nsec: 854775807, sec: 9223372036}\n  reliability: 1"
      serialization_format: cdr
      type: retrieval_msgs/msg/SceneObjects
      type_description_hash: 
        RIHS01_678b17567b6a21500b619286707a9c3390b3df88bf5eafe95b21bd61107e6e06
  version: 8
