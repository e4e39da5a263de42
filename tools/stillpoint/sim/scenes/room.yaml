# Stillpoint's default simulated world: a 10 x 8 x 3 m room (z up, metres) with photographic and
# procedural textures, box props, ceiling lights, three people and a camera route with straight
# runs, sharp turns and a loop back to the start. Every scenario (ideal, low_light, low_texture,
# dynamic, static_people, pushed_object) uses this same route and timing. Textures: `stillpoint sim --list-textures`.
room:
  size: [10.0, 8.0, 3.0]
  walls:                       # x = 0, x = 10, y = 0, y = 8; scale = metres per texture repeat
    - {texture: brick, scale: 1.4}
    - {texture: gravel, scale: 1.6}
    - {texture: grass, scale: 1.5}
    - {texture: brick, scale: 1.1}
  floor: {texture: wood, scale: 1.8}
  ceiling: {texture: noise, scale: 2.5}
props:                         # boxes: center, size [m], yaw [deg]
  - {center: [4.2, 4.6, 0.45], size: [0.9, 0.9, 0.9], yaw: 15, texture: coffee, scale: 0.9}
  - {center: [5.6, 4.4, 0.6], size: [0.7, 1.2, 1.2], yaw: -10, texture: chelsea, scale: 1.2}
  - {center: [5.0, 4.8, 1.5], size: [0.6, 0.6, 0.6], yaw: 40, texture: rocket, scale: 0.6}
  - {center: [6.4, 4.7, 0.35], size: [0.8, 0.8, 0.7], yaw: 5, texture: coins, scale: 0.8}
  - {center: [9.85, 2.2, 1.4], size: [0.1, 1.6, 1.1], yaw: 0, texture: hubble, scale: 1.6}
  - {center: [9.85, 5.4, 1.5], size: [0.1, 1.4, 1.0], yaw: 0, texture: cells, scale: 1.4}
  - {center: [5.0, 0.15, 1.5], size: [2.0, 0.1, 1.2], yaw: 0, texture: clock, scale: 1.2}
  - {center: [3.0, 7.85, 1.4], size: [1.6, 0.1, 1.0], yaw: 0, texture: page, scale: 1.6}
  - {center: [7.0, 7.85, 1.5], size: [1.4, 0.1, 0.9], yaw: 0, texture: colorwheel, scale: 0.9}
  - {center: [0.15, 4.0, 1.5], size: [0.1, 1.8, 1.2], yaw: 0, texture: moon, scale: 1.2}
  - {center: [1.2, 1.0, 1.5], size: [0.4, 0.4, 3.0], yaw: 0, texture: stripes, scale: 1.0}
  - {center: [8.8, 7.0, 1.5], size: [0.4, 0.4, 3.0], yaw: 0, texture: checker, scale: 0.8}
  - {center: [1.0, 6.8, 0.5], size: [1.0, 0.8, 1.0], yaw: 25, texture: retina, scale: 1.0}
lights:
  - {position: [2.5, 2.0, 2.9], intensity: 0.9}
  - {position: [7.5, 2.0, 2.9], intensity: 0.9}
  - {position: [7.5, 6.0, 2.9], intensity: 0.9}
  - {position: [2.5, 6.0, 2.9], intensity: 0.9}
ambient: 0.35                  # light that reaches every surface
agents:                        # people (only in the dynamic scenario)
  - {texture: "person:astronaut", width: 0.9, bottom: 0.85, top: 1.75, speed: 0.7, pause: 1.5,
     path: [[8.8, 0.8], [8.8, 3.6]], start: 0.0}
  - {texture: "person:cameraman", width: 1.3, bottom: 0.45, top: 1.75, speed: 1.1, pause: 2.0,
     path: [[9.3, 3.2], [5.2, 3.2]], start: 1.0}
  - {texture: "person:astronaut", width: 0.9, bottom: 0.85, top: 1.75, speed: 0.5, pause: 3.0,
     path: [[8.7, 7.3], [8.7, 4.6]], start: 0.0}
casts:                         # who is in the room in the other scenarios with people
  static_people:               # people standing or sitting still (shifting slightly); one starts walking at 5 s
    agents:
      - {texture: "person:astronaut", width: 0.9, bottom: 0.85, top: 1.75, speed: 0.0, path: [[9.0, 1.2]],
         fidget_m: 0.03}
      - {texture: "person:astronaut", width: 0.9, bottom: 0.2, top: 1.2, speed: 0.0, path: [[8.6, 2.9]],
         fidget_m: 0.02}       # sitting: a lower, shorter figure
      - {texture: "person:cameraman", width: 1.3, bottom: 0.45, top: 1.75, speed: 0.7, pause: 1.5,
         path: [[9.3, 2.1], [9.3, 4.6]], idle_until: 5.0}
  pushed_object:               # boxes are not a COCO person: only a geometric check can find them
    agents:
      - {texture: "person:astronaut", width: 0.9, bottom: 0.85, top: 1.75, speed: 0.5, pause: 1.0,
         path: [[8.9, 0.5], [8.9, 2.7]], idle_until: 2.0}     # pushes box 0 from 2 s to 6.4 s, then walks back
      - {texture: "person:cameraman", width: 1.3, bottom: 0.45, top: 1.75, speed: 0.6, pause: 2.0,
         path: [[8.2, 3.6], [8.2, 1.2]]}                      # carries box 1
    movers:
      - {size: [0.5, 0.5, 0.6], yaw: 0, texture: coins, scale: 0.5, height: 0.3, speed: 0.5, start: 2.0,
         path: [[8.9, 0.95], [8.9, 3.15]]}
      - {size: [0.4, 0.3, 0.3], yaw: 0, texture: rocket, scale: 0.4, height: 1.0, carried_by: 1,
         offset: [-0.25, 0.0]}
route:
  waypoints: [[3.5, 2.0], [7.5, 2.0], [7.5, 6.0], [2.5, 6.0], [2.5, 2.0]]  # closes back on the first
  height: 1.3                  # [m]
  speed: 0.5                   # [m/s] on straight runs
  turn_rate: 90.0              # [deg/s] at corners
  sway_deg: 2.0                # [deg] gentle yaw/pitch sway
  bob_m: 0.02                  # [m] vertical bob (keeps the path from being a straight line)
