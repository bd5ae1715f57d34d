# Concepts at different levels in the same demonstrations: red objects go into the white
# pallet (an `in` concept whose target keeps colour and shape: level 3) while a blue object is
# stacked on a green one (an `on` concept by colours: level 4). The pallets have no class
# (their ids differ), so the target is named by its achromatic colour: "a white pallet".
name: stack-and-sort
seed: 6
vision: {fps: 30, sigma: 0.0033}
desks:
  - {id: desk1, xy: [0.0, 0.0]}
demonstrations:
  - desk: desk1
    objects:
      - {id: white_pallet_1, shape: pallet, size: [0.30, 0.22, 0.05], rgb: [0.92, 0.92, 0.88], capacity: 4, xy: [-0.20, 0.00]}
      - {id: red_cube_1,   shape: cube, size: 0.05, rgb: [0.85, 0.10, 0.10], xy: [0.05, 0.22]}
      - {id: blue_cube_1,  shape: cube, size: 0.05, rgb: [0.10, 0.20, 0.85], xy: [0.10, -0.20]}
      - {id: green_cube_1, shape: cube, size: 0.05, rgb: [0.10, 0.70, 0.20], xy: [0.25, 0.05]}
    steps:
      - {put: red_cube_1, in: white_pallet_1}
      - {stack: blue_cube_1, onto: green_cube_1}
  - desk: desk1
    objects:
      - {id: white_pallet_2, shape: pallet, size: [0.30, 0.22, 0.05], rgb: [0.90, 0.91, 0.90], capacity: 4, xy: [0.20, 0.05]}
      - {id: red_cylinder_2,   shape: cylinder, size: 0.05, rgb: [0.80, 0.15, 0.12], xy: [-0.30, 0.20]}
      - {id: blue_cylinder_2,  shape: cylinder, size: 0.05, rgb: [0.15, 0.25, 0.80], xy: [-0.05, -0.22]}
      - {id: green_cylinder_2, shape: cylinder, size: 0.05, rgb: [0.20, 0.65, 0.15], xy: [-0.25, -0.05]}
    steps:
      - {stack: blue_cylinder_2, onto: green_cylinder_2}
      - {put: red_cylinder_2, in: white_pallet_2}
reproduction:
  robot: {desk: desk1}
  objects:
    - {id: white_pallet_r, shape: pallet, size: [0.30, 0.22, 0.05], rgb: [0.92, 0.92, 0.90], capacity: 3, desk: desk1, xy: [-0.20, 0.00]}
    - {id: red_cube_r,   shape: cube, size: 0.05, rgb: [0.85, 0.10, 0.10], desk: desk1, xy: [0.10, 0.22]}
    - {id: red_prism_r,  shape: prism, size: 0.05, rgb: [0.80, 0.15, 0.10], desk: desk1, xy: [0.30, -0.20]}
    - {id: blue_cube_r,  shape: cube, size: 0.05, rgb: [0.10, 0.30, 0.90], desk: desk1, xy: [0.05, -0.20]}
    - {id: green_cube_r, shape: cube, size: 0.05, rgb: [0.20, 0.75, 0.30], desk: desk1, xy: [0.25, 0.05]}
  expect:
    concepts:
      - {source: {color: red}, target: {color: white}, relation: in}
      - {source: {color: blue}, target: {color: green}, relation: "on"}
