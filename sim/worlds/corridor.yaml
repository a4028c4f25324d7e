# A corridor 3 m wide with three boxes narrowing it beside the straight path y = 0.
walls:
  - [-2.0, -1.5, 9.0, -1.5]
  - [9.0, -1.5, 9.0, 1.5]
  - [9.0, 1.5, -2.0, 1.5]
  - [-2.0, 1.5, -2.0, -1.5]
boxes:
  - { x: [1.5, 2.0], y: [0.4, 1.5] }
  - { x: [3.0, 3.5], y: [-1.5, -0.42] }
  - { x: [4.5, 5.0], y: [0.45, 1.5] }
