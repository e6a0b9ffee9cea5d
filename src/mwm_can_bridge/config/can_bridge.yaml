# can_bridge_node parameters (the defaults; see the package README, "Parameters").
# ros2 run mwm_can_bridge can_bridge_node --ros-args --params-file <this file>
/**:
  ros__parameters:
    interface: socketcan        # '' = python-can configuration (CAN_INTERFACE, ~/.canrc)
    channel: vcan0              # '' = python-can configuration (CAN_CHANNEL)
    bitrate: 250000
    can_kwargs: ""              # extra can.Bus arguments as JSON, e.g. '{"receive_own_messages": false}'
    dbc_file: ""                # '' = share/mwm_can_bridge/dbc/mwm_j1939.dbc
    mode: ecu                   # ecu | mirror
    engine_address: 0           # 0x00
    transmission_address: 3     # 0x03
    cab_address: 5              # 0x05, -1 = no OPI1
    ecu_address: 39             # 0x27, -1 = accept commands from any source (ecu mode)
    engine_name: ""             # 64-bit NAME as hex string, '' = default
    transmission_name: ""
    cab_name: ""
    ecu_name: ""
    reference_torque: 345.0     # N m (SPN 544)
    command_timeout_periods: 3.0
    idle_speed: 89.0            # rad/s
    max_speed: 251.3            # rad/s
    state_timeout: 0.5          # s
    operator_timeout: 1.0       # s
    forward_operator_input: true
    tx_retries: 2
    reconnect_backoff_max: 5.0  # s
    poll_period_ms: 0.5
    rx_queue_size: 256          # frames; when full the oldest is dropped (counted)
    diagnostics_period: 1.0     # s
    tx_period_ms:
      EEC1: 10.0
      EEC2: 50.0
      LFE1: 100.0
      CCVS1: 100.0
      ETC1: 10.0
      ETC2: 100.0
      HSTS1: 20.0
      HSTS2: 20.0
      OPI1: 20.0
      TC1: 50.0
      HCMD2: 20.0
    rx_period_ms:
      TSC1: 10.0
      HCMD1: 10.0
      TC1: 50.0
      HCMD2: 20.0
