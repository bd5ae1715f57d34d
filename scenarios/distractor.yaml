# yaml-language-server: $schema=../docs/scenario.schema.json
# Not in the paper: red cubes go into the green pallet, while a blue distractor is moved to
# a different, unrelated spot of the desk in each demonstration. The distractor's moves are
# real manipulations (OMUs) but form no cluster, so no concept may come of them. The red
# objects have three different shapes, so only their colour is common to them. There are
# more red cubes in the new scene than the pallet holds: formula 4 fills it.
name: distractor
description: >
  Put red objects into the green pallet; ignore the blue one that is shuffled around.
seed: 7
vision: {fps: 30, sigma: 0.0033}
desks:
  - {id: desk1, xy: [0.0, 0.0]}
  - {id: desk2, xy: [2.5, 0.0]}
demonstrations:
  - desk: desk1
    objects:
      - {id: green_pallet_a, shape: pallet, size: [0.30, 0.22, 0.05], rgb: [0.15, 0.60, 0.20], class: green_pallet, capacity: 4, xy: [-0.25, 0.00]}
      - {id: red_cube_a,   shape: cube,     size: 0.05, rgb: [0.85, 0.10, 0.10], xy: [0.10, 0.22]}
      - {id: red_cyl_a,    shape: cylinder, size: 0.05, rgb: [0.80, 0.15, 0.12], xy: [0.25, -0.20]}
      - {id: blue_cube_a,  shape: cube,     size: 0.05, rgb: [0.10, 0.20, 0.85], xy: [0.20, 0.05]}
    steps:
      - {put: red_cube_a, in: green_pallet_a}
      - {move: blue_cube_a, to: [0.35, -0.25]}
      - {put: red_cyl_a, in: green_pallet_a}
  - desk: desk1
    objects:
      - {id: green_pallet_b, shape: pallet, size: [0.30, 0.22, 0.05], rgb: [0.15, 0.60, 0.20], class: green_pallet, capacity: 4, xy: [0.20, 0.05]}
      - {id: red_prism_b,  shape: prism,    size: 0.05, rgb: [0.85, 0.10, 0.10], xy: [-0.30, 0.20]}
      - {id: blue_cyl_b,   shape: cylinder, size: 0.05, rgb: [0.15, 0.25, 0.80], xy: [-0.25, -0.05]}
    steps:
      - {move: blue_cyl_b, to: [-0.05, 0.25]}
      - {put: red_prism_b, in: green_pallet_b}
reproduction:
  robot: {desk: desk2}
  objects:
    - {id: green_pallet_r, shape: pallet, size: [0.30, 0.22, 0.05], rgb: [0.15, 0.60, 0.20], class: green_pallet, capacity: 4, desk: desk1, xy: [0.00, 0.00]}
    - {id: red_1, shape: cube,     size: 0.05, rgb: [0.85, 0.10, 0.10], desk: desk1, xy: [-0.30, 0.22]}
    - {id: red_2, shape: cylinder, size: 0.05, rgb: [0.85, 0.12, 0.10], desk: desk1, xy: [0.30, 0.22]}
    - {id: red_3, shape: prism,    size: 0.05, rgb: [0.80, 0.15, 0.10], desk: desk2, xy: [-0.20, 0.10]}
    - {id: red_4, shape: cube,     size: 0.05, rgb: [0.90, 0.10, 0.15], desk: desk2, xy: [0.00, 0.10]}
    - {id: red_5, shape: cylinder, size: 0.05, rgb: [0.85, 0.10, 0.10], desk: desk2, xy: [0.20, 0.10]}
    - {id: blue_r, shape: cube,    size: 0.05, rgb: [0.10, 0.20, 0.85], desk: desk1, xy: [0.30, -0.22]}
  expect:
    concepts:
      - {source: {color: red}, target: {instance_of: green_pallet}, relation: in}
    relations: 4
