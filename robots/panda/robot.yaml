# The Franka Emika Panda in PyBullet (pybullet_data's franka_panda/panda.urdf): what
# plans can see and do, and every number the simulated arm and the person pushing it are
# built from. docs/panda.md says where each comes from.
robot: panda
doc: The Franka Emika Panda, a 7-joint collaborative arm, simulated in PyBullet.
percepts:
  - name: joint
    params: [name, value, time]
    key: 1
    doc: One joint position reading in radians, at the robot's sensing time in seconds.
  - name: stiffness
    params: [chain, value]
    key: 1
    doc: "The stiffness the robot reports its motors hold on a chain (panda_arm), read back from them: the least of the chain's joints' (0 limp .. 1 full torque). Reported as the mind starts and after every stiffening."
  - name: link
    params: [state]
    key: 0
    doc: "The link between the mind and the robot: up or down. Reported as the mind starts."
sensors:
  - name: joint_position
    percepts: [joint]
    doc: The joints' position sensors, sampled every sensing period (the Panda's 1 kHz by default).
actions:
  - name: body.set_stiffness
    params: [{name: names, type: text}, {name: stiffness, type: number, range: [0, 1]}]
    doc: "Stiffness 0..1 of a joint or chain (panda_arm): the motors' torque limit, a share of each joint's effort limit."
# The arm's joints as pybullet_data's panda.urdf gives them: range (its limits, rad) and
# velocity (rad/s); the faulty regions are the ones config.faulty_regions derives from the
# URDF's stops (docs/panda.md, "Faulty regions"). tests/test_panda.py reads the URDF and
# checks every number here against it.
joints:
  panda_joint1: {range: [-2.9671, 2.9671], velocity: 2.175}
  panda_joint2: {range: [-1.8326, 1.8326], velocity: 2.175,
                 faulty_region: {side: both, low: 1.7628, medium: 1.8326, high: 1.9326}}
  panda_joint3: {range: [-2.9671, 2.9671], velocity: 2.175}
  panda_joint4: {range: [-3.1416, 0.0], velocity: 2.175,
                 faulty_region: {side: negative, low: 3.0718, medium: 3.1416, high: 3.2416}}
  panda_joint5: {range: [-2.9671, 2.9671], velocity: 2.61}
  panda_joint6: {range: [-0.0873, 3.8223], velocity: 2.61}
  panda_joint7: {range: [-2.9671, 2.9671], velocity: 2.61}
# The Panda's control loop runs at 1 kHz (Franka Control Interface); the thesis sampled
# every 0.52 s (Table 6.10), which is what the thesis profile runs at.
period_s: 0.001
scenarios: {hand-push: dangerous, benign-push: benign, rest: rest}
plans:
  protective: {spd: "plans/protective_spd.plan", pain_matrix: "plans/protective_pain_matrix.plan"}
  thesis: {spd: "plans/spd.plan", pain_matrix: "plans/pain_matrix.plan"}
config:
  hand_link: panda_hand        # where the person pushes: the hand's centre of mass
  chains:
    panda_arm: [panda_joint1, panda_joint2, panda_joint3, panda_joint4, panda_joint5,
                panda_joint6, panda_joint7]
  elbow: panda_joint4          # the joint the person's push folds
  # Faulty regions, derived from the URDF's limits (docs/panda.md, "Faulty regions"):
  # medium is the URDF's stop, low lies `inside_rad` inside it and high `beyond_rad`
  # past it. The elbow's region is at its lower stop (-3.1416 rad, folded): the URDF's
  # upper stop is 0 rad, and a region is declared by its distance from 0 rad, so none can
  # sit there. inside_rad 0.0698 puts low at -3.0718 rad, the lower limit Franka's
  # datasheet gives joint 4. The shoulder (joint 2) has one at each of its stops.
  faulty_regions:
    panda_joint4: {side: negative, inside_rad: 0.0698, beyond_rad: 0.1}
    panda_joint2: {side: both, inside_rad: 0.0698, beyond_rad: 0.1}
  # The ready pose of Franka's own examples: the elbow bent at -2.356 rad.
  initial_pose: {panda_joint1: 0.0, panda_joint2: -0.785, panda_joint3: 0.0,
                 panda_joint4: -2.356, panda_joint5: 0.0, panda_joint6: 1.571,
                 panda_joint7: 0.785}
  # Collaborative: the elbow yields to a person's hand (0.05 x 87 N m), the rest holds.
  collaborative_stiffness: {panda_joint1: 0.6, panda_joint2: 0.6, panda_joint3: 0.6,
                            panda_joint4: 0.05, panda_joint5: 0.8, panda_joint6: 0.8,
                            panda_joint7: 0.8}
  sensor:
    quantum_rad: 1.0e-5        # the readings' resolution (chosen: Franka publishes none)
    noise_std: 0.0             # rad; the safety benchmark turns it on
    # A change within this many noise deviations counts as similar (docs/rules.md, 2).
    similarity_sigmas: 5
    range_tolerance: 0.02      # rad past the joint's range a reading may still be true
    # how much faster than its rated speed (the URDF's velocity limit) a joint may be read
    # moving: its stiffened motor drives it back at that speed, and the readings' rounding
    # and the solver's steps add to it
    speed_tolerance: 0.1
    # The motor's own measurement says the joint moves: its true net motion over the
    # last `moving_window_s` is more than `moving_rad` and than `moving_speed` times it.
    moving_window_s: 0.05
    moving_speed: 0.1          # rad/s
    moving_rad: 0.01
  physics:
    timestep_s: 0.001          # the 1 kHz control rate
    gravity: 0.0               # the Panda's controller compensates gravity
    position_gain: 0.05
    velocity_gain: 1.0
    joint_damping: 0.5         # N m s/rad
  # The person at the hand (as the NAO's hand push, docs/panda.md): their hand moves at
  # `speed_m_s` along the arc that folds the elbow and pushes the Panda's hand through a
  # spring-damper, at most `peak_force_n` (enough to fold the elbow at its collaborative
  # stiffness, 4.35 N m over a lever of about 0.3 m; far short of what full stiffness,
  # 87 N m, holds).
  human:
    peak_force_n: [25.0, 50.0]
    speed_m_s: [0.08, 0.30]
    ramp_s: [0.2, 0.8]
    onset_s: [0.3, 1.5]
    duration_s: [3.0, 6.0]
    jitter_n: 1.0
    spring_n_m: 400.0
    damping_n_s_m: 20.0
    resistance_speed: 0.01     # m/s: slower than this while pushing at the peak force,
    resistance_time_s: 0.15    # for this long, and the person lets go
    release_s: 0.2
    # A benign push: the person folds the elbow only to a target angle well short of
    # its faulty region (from -3.0718 rad), slows down to stop there, holds it, lets go.
    benign:
      target_rad: [-2.80, -2.55]
      decel_m_s2: 0.8
      hold_s: 0.5
