# The replay "robot": no motors, one sensor that feeds recorded joint readings.
# Same manifest format as robots/<name>/robot.yaml (docs/plugins.md).
robot: replay
doc: Feeds recorded joint readings from a CSV file (the thesis's offline scenario).
percepts:
  - name: joint
    params: [name, value, time]
    key: 1          # a new reading of a joint replaces that joint's previous reading
    doc: One joint position reading in radians, at the robot's sensing time in seconds.
  - name: stiffness
    params: [chain, value]
    key: 1
    doc: "The stiffness the robot reports on a chain (0 limp .. 1 full): the replay robot has no motors, so it reports what was commanded, at once."
  - name: link
    params: [state]
    key: 0
    doc: "The link between the mind and the robot: up or down. A replay's link never fails: it reports nothing."
sensors:
  - name: replay
    percepts: [joint]
    doc: "Reads a CSV with columns seq,time_s,value_rad (and optionally trial, joint)."
actions:
  - name: body.set_stiffness
    params: [{name: names, type: text}, {name: stiffness, type: number, range: [0, 1]}]
    doc: "Stiffness 0..1 of a joint or chain (RArm), as NAOqi's setStiffnesses: a torque limit."
