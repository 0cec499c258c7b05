# The node graph of the stand: every topic's name, type, publisher, rate and QoS in one place.
# Rates are in sim-time Hz and must divide the plant's step rate (1 / plant.dt_s) exactly, so that
# a lockstep run publishes exactly rate * duration messages per topic. ``subscribers`` lists the
# nodes that must be matched before the plant starts the clock (those of the run: ``rerun``, the
# live Rerun view, only runs with ./dp run --rerun, which adds it to ``nodes`` in RUN_DIR/graph.yaml;
# ``panel``, the operator panel, only runs with ./dp run --panel).
plant:
  dt_s: 0.05            # RK4 step of the simulator (dissertation §3.2.2)
# One lockstep step = one control tick. Sim time moves on only when the step is answered: by the
# set-points of the tick (the end of the chain qualisys -> observer -> controller -> allocator ->
# bridge, so each of them has answered with its output) and by the nodes listed in answer_from on
# the ack topic. The recorder answers a tick only once it holds every topic's messages up to it,
# i.e. once every node's output of the tick has been delivered.
lockstep:
  step_s: 0.1
  ack_topic: /lockstep/ack
  answer_from: [recorder]
  # The answers may lag this many steps behind the clock (the chain's set-points never do): the
  # recorder then files tick k while tick k+1 runs. The last step is always waited for in full.
  answer_lag_steps: 1
  answer_timeout_s: 10.0   # a node that does not answer a step within this wall time is reported
qos:
  # reliable, volatile, deep enough that a recorder never loses a sample in a lockstep run
  data: {reliability: reliable, durability: volatile, depth: 200}
  clock: {reliability: reliable, durability: volatile, depth: 10}
  # the lockstep handshake (answers, and each node's "my writers are matched"): kept for a reader
  # that matches late, so that no answer is lost to discovery order
  ack: {reliability: reliable, durability: transient_local, depth: 100}
topics:
  clock:               {name: /clock,               type: rosgraph_msgs/msg/Clock,       publisher: plant,   rate_hz: 20, qos: clock, subscribers: [recorder]}
  truth:               {name: /sim/truth,           type: dp_msgs/msg/PlantTruth,        publisher: plant,   rate_hz: 20, subscribers: [qualisys, recorder, rerun]}
  environment:         {name: /sim/environment,     type: dp_msgs/msg/Environment,       publisher: plant,   rate_hz: 10, subscribers: [recorder, rerun]}
  plant_actuators:     {name: /sim/actuators,       type: dp_msgs/msg/ActuatorFeedback,  publisher: plant,   rate_hz: 10, subscribers: [actuator_bridge, recorder]}
  pose:                {name: /qualisys/pose,       type: dp_msgs/msg/MocapPose,         publisher: qualisys, rate_hz: 10, subscribers: [observer, controller, recorder, rerun, panel]}
  observer:            {name: /observer/state,      type: dp_msgs/msg/ObserverState,     publisher: observer, rate_hz: 10, subscribers: [controller, recorder, rerun, panel]}
  control_force:       {name: /control/force,       type: geometry_msgs/msg/WrenchStamped, publisher: controller, rate_hz: 10, subscribers: [allocator, recorder, rerun, panel]}
  dp_status:           {name: /control/status,      type: dp_msgs/msg/DpStatus,          publisher: controller, rate_hz: 10, subscribers: [actuator_bridge, recorder, rerun, panel]}
  allocation:          {name: /allocation/result,   type: dp_msgs/msg/AllocationResult,  publisher: allocator, rate_hz: 10, subscribers: [actuator_bridge, observer, recorder, rerun, panel]}
  setpoints:           {name: /acs/setpoints,       type: dp_msgs/msg/ActuatorSetpoints, publisher: actuator_bridge, rate_hz: 10, subscribers: [plant, recorder, rerun, panel]}
  feedback:            {name: /acs/feedback,        type: dp_msgs/msg/ActuatorFeedback,  publisher: actuator_bridge, rate_hz: 10, subscribers: [allocator, controller, recorder, rerun, panel]}
services:
  set_reference: {name: /control/set_reference, type: dp_msgs/srv/SetReference, server: controller}
  set_mode:      {name: /control/set_mode,      type: dp_msgs/srv/SetMode,      server: controller}
  run_summary:   {name: /control/run_summary,   type: dp_msgs/srv/RunSummary,   server: controller}
  set_recording: {name: /recorder/set_recording, type: std_srvs/srv/SetBool,      server: recorder}
# Events, not samples: published when an alarm is raised or cleared, recorded in the bag beside the
# topics (outside the lockstep's message counts). The stand's links (QTM connection, ACS Modbus
# line): one DiagnosticStatus per event, level ERROR when raised and OK when cleared, name the link
# ("qualisys", "acs"), hardware_id its address. Kept for a late reader (the recorder, the panel).
events:
  stand_alarms: {name: /stand/alarms, type: diagnostic_msgs/msg/DiagnosticArray, publishers: [qualisys, actuator_bridge], qos: ack}
# The operator panel's inputs (./dp panel, ./dp run --panel): published only while an operator
# drives, so not topics of the graph's lockstep or of the bag (what they cause is: the mode, the
# force, the set-points). In manual mode the controller turns the joystick's axes (surge, sway,
# yaw in [-1, 1]) into a force and the bridge takes the manual rpm/azimuth set-points, each while
# its last message is younger than timeout_s (wall time); then zero force / the allocation again.
operator:
  joy:    {name: /panel/joy,    type: sensor_msgs/msg/Joy}
  manual: {name: /panel/manual, type: dp_msgs/msg/ActuatorSetpoints}
  timeout_s: 0.5
# Processes the runner starts, in start order (the plant last: it starts the clock).
nodes: [recorder, qualisys, observer, controller, allocator, actuator_bridge, plant]
