# Parameters of the planner node (node name: planner). Every one is declared with a range by
# arm_traj_planner/config.py; an out-of-range value is refused at start-up and at runtime.
# Units: m, rad, s. Joint order: X, Y, Z (prismatic), Q (revolute).
/**/planner:  # the planner in any namespace
  ros__parameters:
    joint_names: [joint_x, joint_y, joint_z, joint_q]
    position_min: [0.0, 0.0, 0.0, -3.141592653589793]
    position_max: [0.6, 0.6, 0.3, 3.141592653589793]
    max_velocity: [0.5, 0.5, 0.5, 3.0]
    max_acceleration: [2.0, 2.0, 2.0, 10.0]
    max_jerk: [20.0, 20.0, 20.0, 100.0]
    max_duration: 3.0            # s: the time budget of a request that gives 0 (paper: 3 s)
    motion: joint
    # The liquid-aware default (issue 9): the S-curve convolved with a band shaper for the
    # payload mode below, tuned by RTPPSO for least peak |a| and jerk with the residual held
    # below payload_residual_tolerance. The paper's planner by name: profile scurve,
    # objective peak_accel (Eq. 27) or peak_accel_normalized, weight_vibration 0.
    profile: shaped
    shaper: optimized            # zv zvd zvdd ei ei2 ei3 auto optimized
    optimizer: rtppso
    fitness: model
    objective: weighted
    sample_rate_hz: 100.0
    tool_offset: 0.05            # m from the Q axis to the tool point
    max_lateral_acceleration: 2.0  # m/s^2 of the tool in blended corners (liquid tilt ~ a/g)
    blend_policy: objective  # objective: blend or stop, whichever the objective prefers; always: blend
    # The paper's RTPPSO settings (Wu et al. 2024, section 4.1).
    optimizer_particles: 7
    optimizer_iterations: 9
    rtppso_w_min: 0.0
    rtppso_w_max: 1.0
    rtppso_alpha: 2.05
    rtppso_beta: 0.5
    # The payload's slosh mode (a vial of liquid): residual_vibration with fitness: model, and
    # the shaped profile, guard the worst case over f (1 - b) .. f (1 + b).
    payload_frequency_hz: 4.0        # Hz (4 Hz: a 50 mm beaker; lab vials 5-10 Hz)
    payload_damping_ratio: 0.02      # zeta of liquid slosh (about 0.01-0.03)
    payload_frequency_band: 0.1      # b: the frequency is known only to +-10 %
    # identify_payload: the excitation move and the fit (a request's 0 / empty takes these).
    identify_axis: x             # horizontal axis of the excitation move
    identify_amplitude: 0.03     # m, run time-optimally, then back
    identify_duration: 5.0       # s of free decay recorded
    identify_source: auto        # payload/displacement, else imu/data (real arms: only the IMU)
    identify_min_snr: 3.0        # fitted oscillation RMS / residual RMS needed (noise alone: <= 0.3)
    weight_vibration: 0.02             # per decade of residual above the tolerance
    payload_residual_tolerance: 1.0e-8 # m: below this the residual is not traded for |a|
    weight_acceleration: 1.0
    weight_jerk: 0.1
    weight_duration: 0.0
    optimizer_seed_closed_form: true   # start from the closed-form optimum where one exists
    optimizer_seed_baseline: true      # and from the baseline, so a result is never worse
    optimizer_separable: true          # per-axis swarms when the objective separates by axis
    # fitness: sim - candidates are measured on the arms in these namespaces, in parallel.
    sim_namespaces: ["/"]
    trial_reset: reset           # 'reset' (sim, faster than real time) or 'return_move' (real arm)
    trial_transport: record      # with reset: 'record' (one reply per trial) or 'stream' (topics)
    sim_timeout: 5.0             # s an arm may stay silent before SIMULATOR_UNAVAILABLE
    sim_settle_time: 1.0         # s recorded after each candidate, for residual vibration
    sim_filter_cutoff_hz: 20.0   # zero-phase low-pass of measured accelerations
    sim_search_radius: 0.05      # fitness sim: search +-5 % of the box around the best seed
    action_max_goals: 2          # optimize_trajectory goals planned at once; more are rejected
