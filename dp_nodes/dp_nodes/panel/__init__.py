"""The operator panel's pure parts: what the page shows (:mod:`.state`: live values, motion-capture
statistics, spectra), and the HTTP server on 127.0.0.1 that serves the page and takes its commands
(:mod:`.server`). The rclpy side, the node that feeds them and carries the commands to the other
nodes' services, topics and parameters, is :mod:`dp_nodes.nodes.panel_node`."""
