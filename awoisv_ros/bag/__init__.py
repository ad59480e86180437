"""rosbag2 recording (writer) and reading/report of HIL runs, on the rosbags library."""
