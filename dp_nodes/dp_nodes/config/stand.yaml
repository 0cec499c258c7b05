# The real stand's links (./dp run --profile stand): where the motion capture is and how its
# frames map to the DP's frames. Only the hosts named here are ever contacted. Copy this file and
# set the stand's own values; --stand FILE picks it.
qualisys:
  host: 127.0.0.1          # the QTM computer (on the stand: its address on the stand's network)
  port: 22223              # QTM real-time protocol, little-endian TCP port (QTM's default)
  protocol_version: "1.25" # the RT protocol version asked for (qtm-rt's default)
  body: MSV                # the rigid body's name in the QTM project
  rate_hz: 10              # "streamframes frequency:10": the stand's 10 Hz
  stale_s: 0.3             # no frame for this long: the node publishes invalid frames (3 periods)
  max_residual_m: 0.005    # a marker-fit residual above this marks the frame invalid
  timeout_s: 2.0           # a command QTM does not answer within this fails the session
  reconnect_s: 1.0         # wait before connecting again after a loss
  transform:
    qtm_origin_m: [0.0, 0.0] # the QTM origin in the tank/carriage frame [m]
    qtm_yaw_deg: 0.0         # the QTM x axis from the tank's x, counter-clockwise [deg]
    body_offset_m: [0.0, 0.0] # the rigid body's origin in the ship frame (from Lpp/2, centreline) [m]
    body_yaw_deg: 0.0        # the rigid body's x axis from the ship's x, counter-clockwise [deg]
