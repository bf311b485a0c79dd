# One trial of a simulated arm, recorded at the trial sensor rates and sent as one message
# instead of one message per sample (about 880 per 4 s trial on the streamed topics).
# The samples are those the streams (joint_states, imu/data, payload/displacement) carry for
# the same trial: same stamps, same values. Arrays of vectors are row-major: sample i of an
# (n, k) quantity is elements [i * k, (i + 1) * k).
builtin_interfaces/Time start          # sim clock at the trajectory's time 0
float64 physics_rate_hz                # rate of the physics that ran the trial
string[] joint_names                   # order of the joint arrays
int64[] joint_stamps                   # ns on the sim clock, as the joint_states header stamps
float64[] joint_positions              # (n, joints): m, rad
float64[] joint_velocities             # (n, joints): m/s, rad/s
float64[] joint_efforts                # (n, joints): N, N m
int64[] imu_stamps                     # ns, as the imu/data header stamps
float64[] imu_orientation              # (m, 4): x, y, z, w of the IMU frame in the world
float64[] imu_angular_velocity         # (m, 3): rad/s, IMU frame
float64[] imu_linear_acceleration      # (m, 3): m/s^2 specific force, IMU frame (REP 145)
int64[] payload_stamps                 # ns, as the payload/displacement header stamps
float64[] payload_displacement         # (k, 2): m, the liquid relative to the tool, world x, y
