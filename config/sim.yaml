# Parameters of the simulated arm node (node name: sim). Units: m, rad, s, kg, Hz.
/**/sim:  # every arm, in any namespace (sim_1/sim too), not only /sim
  ros__parameters:
    joint_names: [joint_x, joint_y, joint_z, joint_q]
    position_min: [0.0, 0.0, 0.0, -3.141592653589793]
    position_max: [0.6, 0.6, 0.3, 3.141592653589793]
    initial_positions: [0.1, 0.1, 0.05, 0.0]
    physics_rate_hz: 240.0         # physics and servo loop; 1000 to validate a winner (README)
    real_time_factor: 1.0          # 1 = real time; 0 = as fast as possible (use publish_clock)
    publish_clock: false           # publish /clock (sim time) for use_sim_time nodes
    state_publish_rate_hz: 100.0   # /joint_states
    imu_publish_rate_hz: 250.0     # imu/data and payload/displacement
    trial_state_rate_hz: 50.0      # rates in trials (planner fitness: sim), per sim second:
    trial_imu_rate_hz: 120.0       #   what the measurement needs; trials run ~100x real time
    trial_payload_rate_hz: 60.0
    reset_settle_time: 0.25        # s of sim time a reset holds the arm so the servo settles
    imu_frame_id: tool_imu
    interpolate_from_desired_state: false  # JTC's default: a new trajectory starts from the measured state
    tool_offset: 0.05              # m from the Q axis to the tool point (and its IMU)
    payload_mass: 0.05             # kg of liquid on the spring-damper; 0 = no payload
    payload_frequency_hz: 4.0      # natural frequency of the slosh mode
    payload_damping_ratio: 0.02
    model_error: 0.1               # the servo's model believes masses are 10 % heavier
    imu_noise_std: 0.0             # m/s^2 per axis of white accelerometer noise; 0 = exact sensors
    gyro_noise_std: 0.0            # rad/s per axis of white gyro noise
    payload_noise_std: 0.0         # m per axis of white noise on payload/displacement
    noise_seed: 0                  # seed of that noise (repeatable runs)
