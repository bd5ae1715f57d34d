# Known object properties of the recording in frames.csv (made by make_example.py from
# experiment1.yaml: the simulated robot's demonstrations, seen by the simulated camera).
# Format: docs/import.md. rgb is the colour as the camera perceives it.
name: experiment1-recording
desk_height: 0.75
desks:
- id: desk1
  xy: [0.0, 0.0]
  size: [1.0, 0.7]
- id: desk2
  xy: [2.5, 0.0]
  size: [1.0, 0.7]
demonstrations:
- objects:
  - id: green_cube_1
    desk: desk1
    shape: cube
    size: 0.05
    rgb: [0.086, 0.639, 0.18]
  - id: yellow_cube_1
    desk: desk1
    shape: cube
    size: 0.05
    rgb: [0.867, 0.776, 0.086]
  - id: red_cube_1
    desk: desk1
    shape: cube
    size: 0.05
    rgb: [0.776, 0.086, 0.086]
  - id: blue_cube_1
    desk: desk1
    shape: cube
    size: 0.05
    rgb: [0.086, 0.18, 0.776]
- objects:
  - id: green_cylinder_2
    desk: desk1
    shape: cylinder
    size: 0.05
    rgb: [0.161, 0.522, 0.118]
  - id: yellow_prism_2
    desk: desk1
    shape: prism
    size: 0.05
    rgb: [0.69, 0.616, 0.153]
  - id: orange_cylinder_2
    desk: desk1
    shape: cylinder
    size: 0.05
    rgb: [0.78, 0.365, 0.078]
  - id: blue_prism_2
    desk: desk1
    shape: prism
    size: 0.05
    rgb: [0.114, 0.188, 0.616]
