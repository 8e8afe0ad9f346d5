# lab-10: the hardest: a star, an S-curve across the room and a small square, with every distractor
# The paper's lab: a 6.1 m x 3.5 m room (interior [0, 6.1] x [0, 3.5] m in the map frame),
# 2.5 cm cells, walls around it, a cupboard in one corner. Generated, then kept as data:
# every length in metres, every point in the map frame.
# Keys: map (room: width_m, height_m, resolution_m, wall_thickness_m; obstacles: boxes
# [[x_min, y_min], [x_max, y_max]] | file: a map_server YAML), wall_height_m, texture_seed,
# floor (appearance: wood|tiles|carpet|rug|concrete; regions: name, appearance, polygon,
# color_bgr, angle_rad), lighting (ambient; sun_patches: polygon, gain), distractors (kind:
# red_object|standby_led|glossy, xy, size_m, height_m), borders (name, kind: polygon |
# separating, points, keep_off: a point inside the area to keep off), start_poses ([x, y, yaw]).
name: lab-10
description: 'Lab, border map 10: the hardest: a star, an S-curve across the room and a small square,
  with every distractor.'
map:
  room: {width_m: 6.1, height_m: 3.5, resolution_m: 0.025, wall_thickness_m: 0.05}
  obstacles:
  - - [5.5, 3.0]
    - [6.1, 3.5]
wall_height_m: 0.8
texture_seed: 110
floor:
  appearance: tiles
  regions: []
lighting:
  ambient: 0.9
  sun_patches:
  - polygon:
    - [1.0, 0.0]
    - [2.0, 0.0]
    - [2.4, 1.0]
    - [1.4, 1.0]
    gain: 1.8
distractors:
- kind: red_object
  xy: [2.7, 3.0]
  size_m: 0.1
- kind: standby_led
  xy: [0.05, 3.0]
  height_m: 0.4
- kind: glossy
  xy: [3.0, 1.6]
  size_m: 0.18
borders:
- name: star
  kind: polygon
  points:
  - [1.7, 2.75]
  - [1.289, 2.316]
  - [0.749, 2.059]
  - [1.034, 1.534]
  - [1.112, 0.941]
  - [1.7, 1.05]
  - [2.288, 0.941]
  - [2.366, 1.534]
  - [2.651, 2.059]
  - [2.111, 2.316]
  keep_off: [1.7, 1.75]
- name: S-curve
  kind: separating
  points:
  - [3.6, 3.2]
  - [3.825, 2.958]
  - [3.99, 2.717]
  - [4.05, 2.475]
  - [3.99, 2.233]
  - [3.825, 1.992]
  - [3.6, 1.75]
  - [3.375, 1.508]
  - [3.21, 1.267]
  - [3.15, 1.025]
  - [3.21, 0.783]
  - [3.375, 0.542]
  - [3.6, 0.3]
  keep_off: [5.0, 1.75]
# The square was at x 0.3..0.9, y 2.8..3.2: 0.3 m from two walls. The robot stops 0.6 m short
# of the dot, and beyond its far corners there were only 0.3 m of floor to point at, so no
# person (simulated or real) could lead it round them: it cut the square to a wedge that was
# not even closed. Moved to 0.45 m / 0.55 m from the walls (same size, the standby LED still
# 0.4 m from it); the sun patch and the distractors near the borders keep lab-10 the hard case.
- name: square
  kind: polygon
  points:
  - [0.45, 2.5]
  - [1.05, 2.5]
  - [1.05, 2.95]
  - [0.45, 2.95]
  keep_off: [0.75, 2.72]
start_poses:
- [3.0, 0.45, 1.53]
- [5.4, 0.6, 2.69]
- [0.5, 0.5, 0.46]
- [5.6, 2.2, -2.97]
- [3.0, 3.05, -1.53]
- [1.8, 0.45, 0.81]
