"""ROS 1 / ROS 2 bags to Stillpoint datasets, without ROS: rosbags for .bag and rosbag2 folders
(sqlite3 or mcap storage), the mcap library for bare .mcap files."""
