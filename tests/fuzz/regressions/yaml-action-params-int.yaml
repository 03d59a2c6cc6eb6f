robot: x
actions:
  - {name: x.a, params: 5}
