# QoS overrides for `ros2 bag record` (ride_comfort.launch.py passes this file with
# --qos-profile-overrides-path). The IMU and track streams are offered reliable, keep last
# 60 000 (topics.STREAM_DEPTH: a dropped sample is resent when the reader answers the
# writer's heartbeat, so the history must outlast it), and arrive in bursts of 10 samples,
# several bursts per tick faster than real time: the recorder's default queue of 10 would
# overwrite samples before it writes them, and a best-effort reader would not ask for the
# dropped ones again.
/carbody/centre/imu: {history: keep_last, depth: 60000, reliability: reliable, durability: volatile}
/carbody/front/imu: {history: keep_last, depth: 60000, reliability: reliable, durability: volatile}
/carbody/rear/imu: {history: keep_last, depth: 60000, reliability: reliable, durability: volatile}
/track/irregularity: {history: keep_last, depth: 60000, reliability: reliable, durability: volatile}
/vehicle/speed: {history: keep_last, depth: 1200, reliability: reliable, durability: volatile}
