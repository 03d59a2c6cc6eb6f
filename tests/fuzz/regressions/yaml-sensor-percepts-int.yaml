robot: x
sensors:
  - {name: s, percepts: 5}
