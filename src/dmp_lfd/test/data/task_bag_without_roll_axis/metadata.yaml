rosbag2_bagfile_information:
  compression_format: ''
  compression_mode: ''
  custom_data: null
  duration:
    nanoseconds: 0
  files:
  - duration:
      nanoseconds: 0
    message_count: 1
    path: old_task_bag.mcap
    starting_time:
      nanoseconds_since_epoch: 1
  message_count: 1
  relative_file_paths:
  - old_task_bag.mcap
  ros_distro: rosbags
  starting_time:
    nanoseconds_since_epoch: 1
  storage_identifier: mcap
  topics_with_message_count:
  - message_count: 1
    topic_metadata:
      name: /dmp_lfd_task
      offered_qos_profiles: []
      serialization_format: cdr
      type: lfd_msgs/msg/DMPLfDTask
      type_description_hash: 
        RIHS01_420e8bf9589323099082edb9c41b2c438d71db9444ef98101adca4ddca58baa8
  version: 9
