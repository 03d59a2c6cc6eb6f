robot: x
percepts: [{name: p}]
sensors:
  - {name: s, percepts: [[1]]}
