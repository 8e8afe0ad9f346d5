# Nav2 keepout filter fed by the virtual_borders node (vborders ros teach).
#
# Include these blocks in your nav2_params.yaml (or pass this file as a second
# --params-file). The node publishes the keep-out mask itself on /keepout_filter_mask
# (nav_msgs/OccupancyGrid, reliable + transient local, 100 = keep off, 0 elsewhere), so no
# filter_mask_server is needed; only the costmap_filter_info_server, which tells the filter
# where the mask is and how to read it, and a lifecycle manager that activates it.
#
# Start both without a launch file (Jazzy, from this directory):
#   ros2 run nav2_map_server costmap_filter_info_server --ros-args --params-file keepout_params.yaml
#   ros2 run nav2_lifecycle_manager lifecycle_manager --ros-args \
#       -r __node:=lifecycle_manager_costmap_filters --params-file keepout_params.yaml
#
# Inflation: costmap filters are not inflated. keepout_filter comes after inflation_layer
# (the order of Nav2's keepout tutorial), so the planner keeps the robot's *centre* out of a
# taught area but may graze it with the footprint. If the whole footprint must stay out
# (e.g. Smac's feasible planners, which check the centre cost first), add a second
# InflationLayer after keepout_filter, as Nav2's keepout filter page suggests.

costmap_filter_info_server:
  ros__parameters:
    type: 0                               # keepout zones / preferred lanes
    filter_info_topic: "/costmap_filter_info"
    mask_topic: "/keepout_filter_mask"    # what vborders ros teach publishes
    base: 0.0
    multiplier: 1.0

lifecycle_manager_costmap_filters:
  ros__parameters:
    autostart: true
    node_names: ["costmap_filter_info_server"]

global_costmap:
  global_costmap:
    ros__parameters:
      plugins: ["static_layer", "obstacle_layer", "inflation_layer", "keepout_filter"]
      keepout_filter:
        plugin: "nav2_costmap_2d::KeepoutFilter"
        enabled: true
        filter_info_topic: "/costmap_filter_info"

local_costmap:
  local_costmap:
    ros__parameters:
      plugins: ["voxel_layer", "inflation_layer", "keepout_filter"]
      keepout_filter:
        plugin: "nav2_costmap_2d::KeepoutFilter"
        enabled: true
        filter_info_topic: "/costmap_filter_info"
