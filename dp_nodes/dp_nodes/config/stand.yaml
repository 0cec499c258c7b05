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
acs:
  # the actuator control system: Modbus RTU on the stand's RS232 line, or Modbus TCP (a gateway)
  transport: rtu           # rtu | tcp
  serial: {device: /dev/ttyUSB0, baudrate: 19200, parity: N, stopbits: 1, bytesize: 8}
  host: 127.0.0.1          # transport tcp: the gateway
  port: 502                # transport tcp
  device_id: 1             # the ACS's Modbus unit id
  rate_hz: 10              # set-points written and feedback read 10 times a second
  timeout_s: 0.03          # no answer within this: a communication fault for the cycle
  setpoint_timeout_s: 0.5  # no set-points from the chain for this long: zero rpm (the bridge's watchdog)
  registers:
    heartbeat: 0           # holding register: a counter written every cycle (the ACS watches it)
    setpoints: 1           # holding registers: rpm, azimuth per thruster, in `thrusters` order
    feedback: 0            # input registers: rpm, azimuth, status per thruster
  thrusters: [Thr1, Thr2, Thr3, Thr4]
  rpm_per_count: 1.0       # signed 16 bit
  azimuth_deg_per_count: 0.1 # unsigned 16 bit, 0-360 deg from the bow towards port
  rpm_limit: 1500.0        # never more is written (the propellers' 1500 rpm: 3000 rpm motors, 2:1)
