# yaml-language-server: $schema=../docs/scenario.schema.json
# Not in the paper: an absolute-position concept (section 4.7: the workdesk origin as a
# virtual target). In both demonstrations the blue object is put at the same spot of the
# desk, from different start positions; the learning robot must bring the blue object in
# the new scene to that spot of its desk.
name: place
description: >
  Put the blue object at (0.25, 0.20) on the desk, whatever its shape.
seed: 5
vision: {fps: 30, sigma: 0.0033}
desks:
  - {id: desk1, xy: [0.0, 0.0]}
  - {id: desk2, xy: [2.5, 0.0]}
demonstrations:
  - desk: desk1
    objects:
      - {id: blue_cube_1,  shape: cube, size: 0.05, rgb: [0.10, 0.20, 0.85], xy: [-0.05, -0.10]}
      - {id: green_cube_1, shape: cube, size: 0.05, rgb: [0.10, 0.70, 0.20], xy: [0.00, 0.10]}
    steps:
      - {move: blue_cube_1, to: [0.25, 0.20]}
  - desk: desk1
    objects:
      - {id: blue_cylinder_2, shape: cylinder, size: 0.05, rgb: [0.15, 0.25, 0.80], xy: [0.05, -0.10]}
      - {id: red_cube_2,      shape: cube,     size: 0.05, rgb: [0.85, 0.10, 0.10], xy: [-0.20, 0.10]}
    steps:
      - {move: blue_cylinder_2, to: [0.25, 0.20]}
reproduction:
  robot: {desk: desk1}
  objects:
    - {id: blue_prism_r,  shape: prism, size: 0.05, rgb: [0.10, 0.30, 0.90], desk: desk2, xy: [-0.20, -0.10]}
    - {id: yellow_cube_r, shape: cube,  size: 0.05, rgb: [0.90, 0.80, 0.15], desk: desk2, xy: [0.10, 0.00]}
  expect:
    concepts:
      - {source: {color: blue}, target: {place: [0.25, 0.20]}, relation: at}
