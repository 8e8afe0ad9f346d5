# Parameters of the virtual_borders node on a Nav2 robot with a RealSense D435 on a mast:
#   vborders ros teach --params-file vborders_params.yaml \
#     -r camera/color/image_raw:=/camera/camera/color/image_raw \
#     -r camera/color/camera_info:=/camera/camera/color/camera_info \
#     -r camera/depth/image_raw:=/camera/camera/aligned_depth_to_color/image_raw
# (realsense2_camera with align_depth.enable:=true). Every core setting is a parameter too.
virtual_borders:
  ros__parameters:
    pose_source: "odom_amcl"     # odom (nav_msgs/Odometry) + amcl_pose; or "pose"
    max_age_s: 0.3               # frames / odometry older than this by stamp: stop
    clock_tolerance_s: 0.05      # camera and base clocks may differ this much (chrony/NTP)
    activate_on_next: false      # true: the first "next" from the pointer activates
    web_port: 0                  # 8080: the node serves the web page with the live view
    web_host: "127.0.0.1"        # other addresses need VBORDERS_TOKEN in the environment
    follower.max_linear_mps: 0.25
    mount.x_m: 0.1               # base_link -> camera (REP 103), from your URDF
    mount.y_m: 0.0
    mount.z_m: 0.5
    mount.pitch_rad: 0.6         # pitched down
    device: "pointer"            # or "marker": the paper's ArUco cards instead of the pointer
    marker.markers.dictionary: "DICT_4X4_50"
    marker.markers.follow_id: 0  # the card to follow; next_id 1, previous_id 2
    marker.markers.side_m: 0.15  # printed marker side, black border included
    marker.events.hold_s: 1.0    # show the next / previous card this long for its event
