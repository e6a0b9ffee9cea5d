# can_bridge_node parameters (the defaults; see the package README, "Parameters").
# ros2 run mwm_can_bridge can_bridge_node --ros-args --params-file <this file>
# The engine's idle and maximum speed and reference torque are the packaged plant's
# (mwm_plant.machine). GENERATED from mwm_can_bridge.params.SCHEMA: do not edit;
# regenerate with `python ros2_ws/gen_docs.py --write`.
/**:
  ros__parameters:
    interface: socketcan  # python-can interface; '' = python-can configuration; a string
    channel: vcan0  # CAN channel; '' = python-can configuration; a string
    bitrate: 250000  # J1939: 250000 or 500000; the bus load base [bit/s]; a whole number in [10000, 1e+06]
    can_kwargs: ''  # extra can.Bus keyword arguments as a JSON object; a string
    dbc_file: ''  # DBC file; '' = installed share/mwm_can_bridge/dbc/mwm_j1939.dbc; a string
    mode: ecu  # ecu: ECU frames -> actuator_command; mirror: the reverse; one of ecu, mirror
    engine_address: 0  # source address of the emulated engine; a whole number in [0, 253]
    transmission_address: 3  # ... of the emulated transmission; a whole number in [0, 253]
    cab_address: 5  # ... of the emulated cab controls (OPI1); -1 = off; a whole number in [-1, 253]
    ecu_address: 39  # HST controller ECU (expected source; -1 = any); a whole number in [-1, 253]
    engine_name: ''  # 64-bit J1939 NAME (hex string); '' = default; a string
    transmission_name: ''  # 64-bit J1939 NAME (hex string); '' = default; a string
    cab_name: ''  # 64-bit J1939 NAME (hex string); '' = default; a string
    ecu_name: ''  # NAME of the mirrored controller in mirror mode; '' = default; a string
    reference_torque: 345.0  # engine reference torque (SPN 544) = 100 % in EEC1; the plant's peak torque [N m]; a number in [1, 100000]
    command_timeout_periods: 3.0  # missed periods before a command times out; a number in [1, 100]
    idle_speed: 89.0117918517108  # engine speed request without TSC1 and pedal; the plant's engine.idle_speed_rpm [rad/s]; a number in [0, 841.096]
    max_speed: 251.32741228718345  # request at full pedal without TSC1; the plant's engine.max_speed_rpm [rad/s]; a number in [0, 841.096]
    state_timeout: 0.5  # without machine_state: 'not available' [s]; a number in [0.01, 60]
    operator_timeout: 1.0  # without operator_input: pedal unknown [s]; a number in [0.01, 60]
    forward_operator_input: true  # subscribe operator_input: EEC2 pedal, OPI1; true or false
    tx_retries: 2  # retries of a frame when the transmit queue is full; a whole number in [0, 100]
    reconnect_backoff_max: 5.0  # maximum wait between reconnects [s]; a number in [0.1, 600]
    rx_buffer_bytes: 0  # SocketCAN receive buffer asked of the kernel; 0 = its default (rmem_default) [byte]; a whole number in [0, 1e+08]
    poll_period_ms: 0.5  # minimum sleep of the timer thread [ms]; a number in [0.1, 10]
    rx_queue_size: 256  # frames queued; when full the oldest is dropped; a whole number in [8, 100000]
    realtime_priority: 0  # SCHED_FIFO priority (1-99) of the node's threads; 0 = normal scheduling (off); refused without the right: one warning, normal scheduling; a whole number in [0, 99]
    diagnostics_period: 1.0  # between diagnostics messages [s]; a number in [0.05, 60]
    tx_period_ms:
      EEC1: 10.0  # period of EEC1 [ms]; a number in [1, 10000]
      EEC2: 50.0  # period of EEC2 [ms]; a number in [1, 10000]
      LFE1: 100.0  # period of LFE1 [ms]; a number in [1, 10000]
      CCVS1: 100.0  # period of CCVS1 [ms]; a number in [1, 10000]
      ETC1: 10.0  # period of ETC1 [ms]; a number in [1, 10000]
      ETC2: 100.0  # period of ETC2 [ms]; a number in [1, 10000]
      HSTS1: 20.0  # period of HSTS1 [ms]; a number in [1, 10000]
      HSTS2: 20.0  # period of HSTS2 [ms]; a number in [1, 10000]
      OPI1: 20.0  # period of OPI1 [ms]; a number in [1, 10000]
      TC1: 50.0  # period of TC1 [ms]; a number in [1, 10000]
      HCMD2: 20.0  # period of HCMD2 [ms]; a number in [1, 10000]
    rx_period_ms:
      TSC1: 10.0  # expected period of TSC1 [ms]; a number in [1, 10000]
      HCMD1: 10.0  # expected period of HCMD1 [ms]; a number in [1, 10000]
      TC1: 50.0  # expected period of TC1 [ms]; a number in [1, 10000]
      HCMD2: 20.0  # expected period of HCMD2 [ms]; a number in [1, 10000]
