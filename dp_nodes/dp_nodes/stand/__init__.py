"""The real stand's links, without ROS: the Qualisys (QTM real-time protocol) client and the
pure conversions of what it reports into the DP's frames. The rclpy nodes use these; the tests
run them against :mod:`dp_nodes.emulators` on 127.0.0.1."""
