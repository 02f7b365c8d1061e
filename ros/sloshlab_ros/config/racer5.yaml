# ROS 1 parameters of sloshlab's driver-side nodes for the Comau Racer5-0.80.
# Loaded by launch/driver_side.launch with <rosparam file=... command="load"/>; each
# section is the private namespace (~name) of the node of that name. The flags of
# 'sloshlab driver' / 'sloshlab action' override them. Joint names and limits come from
# the robot data (sloshlab.robots) unless set here. SI units; the unit is in the name.
comau_smart_six_driver:
  robot: racer5
  rate_hz: 500.0          # the C4G's control rate
  deadline_ms: 50.0       # longest gap between commands while moving (RTAI driver: 2)
  # acceleration_limits: [...]   # rad/s^2 per joint; default: the robot's limits
fjt_action_server:
  robot: racer5
  overrun: stop           # stop (safe stop on a missed deadline) or warn
  max_lateness_ms: 10.0
  watchdog_ms: 100.0      # abort when the newest joint state is older than this
  feedback_rate_hz: 50.0
ee_action_server:
  robot: racer5
  overrun: stop
  max_lateness_ms: 10.0
  watchdog_ms: 100.0
  feedback_rate_hz: 50.0
