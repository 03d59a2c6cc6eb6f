# The peer benchmark's "robot": one percept and three actions that only count their calls
# (bench/peer.py binds them). Check the plan with:
#   asaf-bdi check --manifest bench/robot.yaml bench/peer.plan
robot: bench
doc: The peer benchmark's counting plugin.
percepts:
  - name: joint
    params: [value]
    key: 0
    doc: The elbow angle in radians; each reading replaces the last.
actions:
  - name: bench.set_stiffness
    params: [{name: stiffness, type: number}]
    doc: Counts its calls.
  - name: bench.say
    params: [{name: text, type: string}]
    doc: Counts its calls.
  - name: bench.alert
    params: [{name: text, type: string}]
    doc: Counts its calls.
