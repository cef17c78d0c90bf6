# QoS overrides for `ros2 bag record` (ride_comfort.launch.py passes this file with
# --qos-profile-overrides-path). The IMU and track topics are best effort and arrive in
# bursts of 10 samples, several bursts per tick when the simulator runs faster than real
# time: the recorder's default queue would overwrite samples before it writes them.
/carbody/centre/imu: {history: keep_last, depth: 2000, reliability: best_effort, durability: volatile}
/carbody/front/imu: {history: keep_last, depth: 2000, reliability: best_effort, durability: volatile}
/carbody/rear/imu: {history: keep_last, depth: 2000, reliability: best_effort, durability: volatile}
/track/irregularity: {history: keep_last, depth: 2000, reliability: best_effort, durability: volatile}
