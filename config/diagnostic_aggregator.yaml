# diagnostic_aggregator analyzers for ride_comfort_ros: every point's status under
# "Vehicle/Ride comfort" (the estimator's statuses are named "ride_comfort: <point>").
# ros2 run diagnostic_aggregator aggregator_node --ros-args --params-file <this file>
analyzers:
  ros__parameters:
    path: Vehicle
    ride_comfort:
      type: diagnostic_aggregator/GenericAnalyzer
      path: Ride comfort
      contains: ['ride_comfort']     # veh1/ride_comfort: centre too (namespaced estimators)
