# An `at` concept where objects are put down with nothing under them, beside the `on`
# concepts of the tower built on top: each demonstration first puts the green object at the
# same desk spot, then stacks yellow on it and red on yellow.
name: tower-at-spot
seed: 4
vision: {fps: 30, sigma: 0.0033}
desks:
  - {id: desk1, xy: [0.0, 0.0]}
demonstrations:
  - desk: desk1
    objects:
      - {id: green_cube_1,  shape: cube, size: 0.05, rgb: [0.10, 0.70, 0.20], xy: [-0.20, 0.15]}
      - {id: yellow_cube_1, shape: cube, size: 0.05, rgb: [0.95, 0.85, 0.10], xy: [0.00, -0.15]}
      - {id: red_cube_1,    shape: cube, size: 0.05, rgb: [0.85, 0.10, 0.10], xy: [0.25, 0.15]}
    steps:
      - {move: green_cube_1, to: [0.15, -0.05]}
      - {stack: yellow_cube_1, onto: green_cube_1}
      - {stack: red_cube_1, onto: yellow_cube_1}
  - desk: desk1
    objects:
      - {id: green_cylinder_2,  shape: cylinder, size: 0.05, rgb: [0.20, 0.65, 0.15], xy: [-0.25, -0.15]}
      - {id: yellow_cylinder_2, shape: cylinder, size: 0.05, rgb: [0.90, 0.80, 0.20], xy: [-0.10, 0.20]}
      - {id: red_cylinder_2,    shape: cylinder, size: 0.05, rgb: [0.85, 0.12, 0.10], xy: [0.30, 0.20]}
    steps:
      - {move: green_cylinder_2, to: [0.15, -0.05]}
      - {stack: yellow_cylinder_2, onto: green_cylinder_2}
      - {stack: red_cylinder_2, onto: yellow_cylinder_2}
reproduction:
  robot: {desk: desk1}
  objects:
    - {id: green_cube_r,  shape: cube, size: 0.05, rgb: [0.20, 0.75, 0.30], desk: desk1, xy: [-0.20, 0.15]}
    - {id: yellow_cube_r, shape: cube, size: 0.05, rgb: [0.90, 0.80, 0.15], desk: desk1, xy: [0.00, 0.20]}
    - {id: red_cube_r,    shape: cube, size: 0.05, rgb: [0.80, 0.15, 0.10], desk: desk1, xy: [-0.25, -0.15]}
  expect:
    concepts:
      - {source: {color: green}, target: {place: [0.15, -0.05]}, relation: at}
      - {source: {color: yellow}, target: {color: green}, relation: "on"}
      - {source: {color: red}, target: {color: yellow}, relation: "on"}
