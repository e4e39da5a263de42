# Two identical rooms side by side for perceptual-aliasing tests (loop closing must not take the
# second room for the first): a 20 x 8 x 3 m hall split at x = 10 by a thin wall with a doorway at
# its north end (y 5.6-8). Room B (x 10-20) holds a copy of every prop and light of room A
# (x 0-10) moved 10 m along x, and the hall's long walls, floor and ceiling repeat with a period
# that divides 10 m, so standing at (x + 10, y) looking the same way shows (nearly) the same image
# as at (x, y); only B's west side differs (the divider's face instead of A's west wall). The route
# drives A's first leg, crosses to B, drives B's copy of that leg (the aliased views), comes back
# through the doorway and returns to its start (the true revisit). ideal scenario; no people.
room:
  size: [20.0, 8.0, 3.0]
  walls:                       # x = 0, x = 20, y = 0, y = 8; scale = metres per texture repeat
    - {texture: brick, scale: 1.25}
    - {texture: gravel, scale: 1.25}
    - {texture: grass, scale: 1.25}
    - {texture: brick, scale: 1.25}
  floor: {texture: wood, scale: 2.0}
  ceiling: {texture: noise, scale: 2.5}
props:                         # room A's props, then their copies in room B (x + 10)
  - {center: [10.05, 2.8, 1.5], size: [0.1, 5.6, 3.0], yaw: 0, texture: gravel, scale: 1.25}  # the divider
  - {center: [4.2, 4.6, 0.45], size: [0.9, 0.9, 0.9], yaw: 15, texture: coffee, scale: 0.9}
  - {center: [5.6, 4.4, 0.6], size: [0.7, 1.2, 1.2], yaw: -10, texture: chelsea, scale: 1.2}
  - {center: [5.0, 4.8, 1.5], size: [0.6, 0.6, 0.6], yaw: 40, texture: rocket, scale: 0.6}
  - {center: [6.4, 4.7, 0.35], size: [0.8, 0.8, 0.7], yaw: 5, texture: coins, scale: 0.8}
  - {center: [9.95, 2.2, 1.4], size: [0.1, 1.6, 1.1], yaw: 0, texture: hubble, scale: 1.6}
  - {center: [9.95, 4.5, 1.5], size: [0.1, 1.2, 0.9], yaw: 0, texture: cells, scale: 1.2}
  - {center: [5.0, 0.15, 1.5], size: [2.0, 0.1, 1.2], yaw: 0, texture: clock, scale: 1.2}
  - {center: [3.0, 7.85, 1.4], size: [1.6, 0.1, 1.0], yaw: 0, texture: page, scale: 1.6}
  - {center: [7.0, 7.85, 1.5], size: [1.4, 0.1, 0.9], yaw: 0, texture: colorwheel, scale: 0.9}
  - {center: [0.15, 4.0, 1.5], size: [0.1, 1.8, 1.2], yaw: 0, texture: moon, scale: 1.2}
  - {center: [1.2, 1.0, 1.5], size: [0.4, 0.4, 3.0], yaw: 0, texture: stripes, scale: 1.0}
  - {center: [8.8, 4.0, 1.5], size: [0.4, 0.4, 3.0], yaw: 0, texture: checker, scale: 0.8}
  - {center: [1.0, 3.5, 0.5], size: [1.0, 0.8, 1.0], yaw: 25, texture: retina, scale: 1.0}
  - {center: [14.2, 4.6, 0.45], size: [0.9, 0.9, 0.9], yaw: 15, texture: coffee, scale: 0.9}
  - {center: [15.6, 4.4, 0.6], size: [0.7, 1.2, 1.2], yaw: -10, texture: chelsea, scale: 1.2}
  - {center: [15.0, 4.8, 1.5], size: [0.6, 0.6, 0.6], yaw: 40, texture: rocket, scale: 0.6}
  - {center: [16.4, 4.7, 0.35], size: [0.8, 0.8, 0.7], yaw: 5, texture: coins, scale: 0.8}
  - {center: [19.95, 2.2, 1.4], size: [0.1, 1.6, 1.1], yaw: 0, texture: hubble, scale: 1.6}
  - {center: [19.95, 4.5, 1.5], size: [0.1, 1.2, 0.9], yaw: 0, texture: cells, scale: 1.2}
  - {center: [15.0, 0.15, 1.5], size: [2.0, 0.1, 1.2], yaw: 0, texture: clock, scale: 1.2}
  - {center: [13.0, 7.85, 1.4], size: [1.6, 0.1, 1.0], yaw: 0, texture: page, scale: 1.6}
  - {center: [17.0, 7.85, 1.5], size: [1.4, 0.1, 0.9], yaw: 0, texture: colorwheel, scale: 0.9}
  - {center: [10.15, 4.0, 1.5], size: [0.1, 1.8, 1.2], yaw: 0, texture: moon, scale: 1.2}
  - {center: [11.2, 1.0, 1.5], size: [0.4, 0.4, 3.0], yaw: 0, texture: stripes, scale: 1.0}
  - {center: [18.8, 4.0, 1.5], size: [0.4, 0.4, 3.0], yaw: 0, texture: checker, scale: 0.8}
  - {center: [11.0, 3.5, 0.5], size: [1.0, 0.8, 1.0], yaw: 25, texture: retina, scale: 1.0}
lights:
  - {position: [2.5, 2.0, 2.9], intensity: 0.9}
  - {position: [7.5, 2.0, 2.9], intensity: 0.9}
  - {position: [7.5, 6.0, 2.9], intensity: 0.9}
  - {position: [2.5, 6.0, 2.9], intensity: 0.9}
  - {position: [12.5, 2.0, 2.9], intensity: 0.9}
  - {position: [17.5, 2.0, 2.9], intensity: 0.9}
  - {position: [17.5, 6.0, 2.9], intensity: 0.9}
  - {position: [12.5, 6.0, 2.9], intensity: 0.9}
ambient: 0.35
agents: []
route:
  # A's first leg east (the views B repeats), north, through the doorway at y = 7, B's copy of the
  # first leg from x = 12.5, north, back west through the doorway at y = 6.2, south, and east to the start.
  waypoints: [[3.5, 2.0], [7.5, 2.0], [7.5, 7.0], [12.5, 7.0], [12.5, 2.0], [17.5, 2.0], [17.5, 6.2],
              [2.5, 6.2], [2.5, 2.0]]
  height: 1.3                  # [m]
  speed: 1.0                   # [m/s] on straight runs
  turn_rate: 90.0              # [deg/s] at corners
  sway_deg: 2.0                # [deg] gentle yaw/pitch sway
  bob_m: 0.02                  # [m] vertical bob
