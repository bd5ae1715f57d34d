# yaml-language-server: $schema=../docs/scenario.schema.json
# Not in the paper: a tower of four colours (green, yellow, red, blue from the bottom up),
# demonstrated twice with objects of different shapes. Three "on" concepts must be learned;
# the clusters between non-adjacent layers (red over green, blue over yellow, blue over
# green) are no members of the "on" prototype and must be dropped.
name: tower4
description: >
  Stack four objects as a tower green-yellow-red-blue, whatever their shapes. The learning
  robot builds the same tower from cylinders spread over two desks.
seed: 4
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
      - {id: blue_cube_1,   shape: cube, size: 0.05, rgb: [0.10, 0.20, 0.85], xy: [0.25, -0.20]}
    steps:
      - {stack: yellow_cube_1, onto: green_cube_1}
      - {stack: red_cube_1, onto: yellow_cube_1}
      - {stack: blue_cube_1, onto: red_cube_1}
  - desk: desk1
    objects:
      - {id: green_prism_2,     shape: prism,    size: 0.05, rgb: [0.20, 0.65, 0.15], xy: [0.15, -0.10]}
      - {id: yellow_cylinder_2, shape: cylinder, size: 0.05, rgb: [0.90, 0.80, 0.20], xy: [-0.20, -0.10]}
      - {id: red_prism_2,       shape: prism,    size: 0.05, rgb: [0.85, 0.15, 0.10], xy: [-0.05, 0.18]}
      - {id: blue_cylinder_2,   shape: cylinder, size: 0.05, rgb: [0.15, 0.25, 0.80], xy: [0.25, 0.20]}
    steps:
      - {stack: yellow_cylinder_2, onto: green_prism_2}
      - {stack: red_prism_2, onto: yellow_cylinder_2}
      - {stack: blue_cylinder_2, onto: red_prism_2}
reproduction:
  robot: {desk: desk1}
  objects:
    - {id: green_cyl_r,  shape: cylinder, size: 0.05, rgb: [0.20, 0.75, 0.30], desk: desk2, xy: [0.10, 0.10]}
    - {id: blue_cyl_r,   shape: cylinder, size: 0.05, rgb: [0.10, 0.30, 0.90], desk: desk1, xy: [-0.20, 0.15]}
    - {id: yellow_cyl_r, shape: cylinder, size: 0.05, rgb: [0.90, 0.80, 0.15], desk: desk1, xy: [0.00, 0.00]}
    - {id: red_cyl_r,    shape: cylinder, size: 0.05, rgb: [0.80, 0.15, 0.10], desk: desk2, xy: [0.20, -0.10]}
  expect:
    concepts:
      - {source: {color: yellow}, target: {color: green},  relation: "on"}
      - {source: {color: red},    target: {color: yellow}, relation: "on"}
      - {source: {color: blue},   target: {color: red},    relation: "on"}
    relations: 3
