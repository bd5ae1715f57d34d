# Blind spot "place pre-empts relation": both demonstrations build the same traffic-light
# tower on a green block that stands at the same desk spot (the paper's 4.8 example). The
# yellow and red objects then also come to rest at nearly the same desk place each time;
# they rest *on* something, so the learner must find the `on` concepts, not "at (-0.20, 0.10)".
name: same-spot-towers
seed: 3
vision: {fps: 30, sigma: 0.0033}
desks:
  - {id: desk1, xy: [0.0, 0.0]}
  - {id: desk2, xy: [2.5, 0.0]}
demonstrations:
  - desk: desk1
    objects:
      - {id: green_cube_1,  shape: cube, size: 0.05, rgb: [0.10, 0.70, 0.20], xy: [-0.20, 0.10]}
      - {id: yellow_cube_1, shape: cube, size: 0.05, rgb: [0.95, 0.85, 0.10], xy: [0.00, -0.15]}
      - {id: red_cube_1,    shape: cube, size: 0.05, rgb: [0.85, 0.10, 0.10], xy: [0.20, 0.10]}
    steps:
      - {stack: yellow_cube_1, onto: green_cube_1}
      - {stack: red_cube_1, onto: yellow_cube_1}
  - desk: desk1
    objects:
      - {id: green_cylinder_2,  shape: cylinder, size: 0.05, rgb: [0.20, 0.65, 0.15], xy: [-0.20, 0.10]}
      - {id: yellow_cylinder_2, shape: cylinder, size: 0.05, rgb: [0.90, 0.80, 0.20], xy: [0.15, -0.10]}
      - {id: red_cylinder_2,    shape: cylinder, size: 0.05, rgb: [0.85, 0.12, 0.10], xy: [0.25, 0.20]}
    steps:
      - {stack: yellow_cylinder_2, onto: green_cylinder_2}
      - {stack: red_cylinder_2, onto: yellow_cylinder_2}
reproduction:
  robot: {desk: desk2}
  objects:
    - {id: green_cube_r,  shape: cube, size: 0.05, rgb: [0.20, 0.75, 0.30], desk: desk1, xy: [0.10, 0.10]}
    - {id: yellow_cube_r, shape: cube, size: 0.05, rgb: [0.90, 0.80, 0.15], desk: desk2, xy: [0.00, 0.00]}
    - {id: red_cube_r,    shape: cube, size: 0.05, rgb: [0.80, 0.15, 0.10], desk: desk2, xy: [0.20, -0.10]}
  expect:
    concepts:
      - {source: {color: yellow}, target: {color: green}, relation: "on"}
      - {source: {color: red}, target: {color: yellow}, relation: "on"}
