name: jogger_park_pedestrians
description: The park loop of jogger_park_loop with six pedestrians crossing the path between the jogger and the robot (thesis Fig. 5.12) — they never come within 1.5 m of the jogger, so the robot meets them; HBZ-TT + local planner
robot: {preset: summit_xl, controller_icr: grass}
terrain: {name: grass, roughness: 0.03}
# the jogger's route: a park path that bends round a tree and a bench
path:
  points: [[0, 0], [20, 0], [23, 1.8], [27, 1.8], [30, 0], [45, 0], [50, 5], [50, 20], [45, 25], [30, 25],
           [27, 27], [22, 27], [19, 25], [5, 25], [0, 20], [0, 5], [0, 0]]
controller: kinematic_hbz_tt
speed: 2.9  # top following speed
target:
  loop: true
  legs:
    - {speed_mps: 1.4, duration_s: 10}
    - {speed_mps: 2.5, distance_m: 120}
    - {speed_mps: 0.0, duration_s: 5}
    - {speed_mps: 2.2, distance_m: 150}
    - {speed_mps: 1.2, distance_m: 30}
    - {speed_mps: 0.0, duration_s: 5}
  detector: {noise_std_m: 0.05, range_m: 12.0, fov_deg: 270, miss_probability: 0.05, rate_hz: 10}
following: {desired_distance_m: 2.0}
obstacles:
  - {type: circle, x: 25.0, y: 0.2, radius: 0.6}    # the tree the path bends round
  - {type: box, x: 24.5, y: 25.4, length: 2.0, width: 0.7}  # the bench
  - {type: circle, x: 48.6, y: 1.4, radius: 0.35}   # trees inside the corners
  - {type: circle, x: 48.4, y: 23.6, radius: 0.35}
  - {type: circle, x: 1.5, y: 23.6, radius: 0.35}
  - {type: circle, x: 12.0, y: 1.3, radius: 0.3}    # a post beside the path
  - {type: box, x: 38.0, y: -1.4, length: 1.5, width: 0.6}  # a bin on the outside
  - {type: circle, x: 51.4, y: 12.0, radius: 0.4}
  # pedestrians (circles of 0.3 m) walking to and fro across the path, pausing 2 s at each end; their start
  # delays keep them at least 1.5 m from the jogger all run long (they cross behind the jogger, in the
  # robot's way)
  - {type: circle, radius: 0.3, motion: {type: crossing, points: [[14, -4], [14, 4]], speed_mps: 1.2, start_delay_s: 4.5}}
  - {type: circle, radius: 0.3, motion: {type: crossing, points: [[54, 15], [46, 15]], speed_mps: 1.0}}
  - {type: circle, radius: 0.3, motion: {type: crossing, points: [[36, 29], [36, 21]], speed_mps: 1.4}}
  - {type: circle, radius: 0.3, motion: {type: crossing, points: [[-4, 12], [4, 12]], speed_mps: 1.1, start_delay_s: 3.0}}
  - {type: circle, radius: 0.3, motion: {type: crossing, points: [[10, 26.6], [19, 26.6]], speed_mps: 1.0}}
  - {type: circle, radius: 0.3, motion: {type: crossing, points: [[40, -3.5], [40, 3.5]], speed_mps: 1.3, start_delay_s: 2.0}}
sensors:
  lidar: {range_max_m: 12.0, fov_deg: 270, resolution_deg: 1.0, noise_std_m: 0.01, rate_hz: 10}
local_planner: {name: astar_restructured, k_o: 0.3}
collision_avoider: {}
sim: {duration_s: 160}
seed: 0
