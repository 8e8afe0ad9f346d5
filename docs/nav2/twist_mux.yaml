# twist_mux between Nav2 and the virtual_borders node.
#
# The node publishes on cmd_vel_teach only while a teaching session is active (between
# ~/activate and ~/deactivate), at the camera rate; twist_mux gives it the base over Nav2
# while it does, and hands the base back to Nav2 `timeout` seconds after its last command
# (the node sends one zero when it deactivates, then nothing).
#
#   ros2 run twist_mux twist_mux --ros-args --params-file twist_mux.yaml -r cmd_vel_out:=cmd_vel
#
# and remap Nav2's output to cmd_vel_nav (in Jazzy: the velocity_smoother's or the
# collision_monitor's cmd_vel output, e.g. -r cmd_vel:=cmd_vel_nav for the last of them).
twist_mux:
  ros__parameters:
    topics:
      navigation:
        topic: cmd_vel_nav
        timeout: 0.5
        priority: 10
      teaching:
        topic: cmd_vel_teach
        timeout: 0.5
        priority: 100
