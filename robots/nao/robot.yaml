# The NAO right arm in PyBullet: what plans can see and do, and every number the
# simulated arm is built from. Nothing of this lives in code (robots/nao/*.py).
robot: nao
doc: The NAO humanoid's right arm on a fixed torso, simulated in PyBullet.
percepts:
  - name: joint
    params: [name, value, time]
    key: 1
    doc: One joint position reading in radians, at the robot's sensing time in seconds.
  - name: stiffness
    params: [chain, value]
    key: 1
    doc: "The stiffness the robot reports its motors hold on a chain (RArm), read back from them: the least of the chain's joints' (0 limp .. 1 full torque). Reported as the mind starts, after every stiffening and when the link comes back."
  - name: link
    params: [state]
    key: 0
    doc: "The link between the mind and the robot: up or down (a read that failed). Reported as the mind starts and whenever it changes."
sensors:
  - name: joint_position
    percepts: [joint]
    doc: The magnetic rotary encoders (12 bits), sampled every sensing period.
  - name: camera
    percepts: []
    doc: An offscreen camera (CPU renderer) for the empathy scenario.
actions:
  - name: body.set_stiffness
    params: [{name: names, type: text}, {name: stiffness, type: number, range: [0, 1]}]
    doc: "Stiffness 0..1 of a joint or chain (RArm), as NAOqi's setStiffnesses: a torque limit."
  - name: nao.set_stiffness
    params: [{name: names, type: text}, {name: stiffness, type: number, range: [0, 1]}]
    doc: "The same, under NAOqi's name for it."
  - name: nao.approach
    params: [{name: target, type: text}]
    doc: "Walk towards the scene: the Observer's base moves, reported done on arrival."
  - name: nao.say
    params: [{name: text, type: string}]
    doc: "Say a text: printed, traced, and spoken to a WAV file when espeak-ng is installed."
# The right arm's joints on the default model, NAO V3.2: each one's range (App. B,
# Table B.8, radians), its motor's speed limit (rad/s, the V5 URDF) and, for the elbow,
# the thesis's faulty region (docs/rules.md, section 5), which sits at the V3.2 stop,
# 1.5621. The V3.3's differ (config.models.v3.3 below).
joints:
  RShoulderPitch: {range: [-2.0857, 2.0857], velocity: 8.26797}
  RShoulderRoll: {range: [-1.6494, -0.0087], velocity: 7.19407}
  RElbowYaw: {range: [-2.0857, 2.0857], velocity: 8.26797}
  RElbowRoll: {range: [0.0087, 1.5621], velocity: 7.19407,
               faulty_region: {side: positive, low: 1.5521, medium: 1.5621, high: 1.6621}}
  RWristYaw: {range: [-1.8238, 1.8238], velocity: 24.6229}
# NAO's DCM reads its joint sensors every 10 ms; the thesis sampled every 0.52 s
# (Table 6.10), which is what the thesis profile runs at (asaf_bdi/profiles.py).
period_s: 0.01
# The simulated episodes (asaf-bdi run --scenario, bench safety): a push towards the
# elbow's faulty region, one that stops well inside its safe range, nobody touching it.
scenarios: {hand-push: dangerous, benign-push: benign, rest: rest}
# The plans of each profile and model (asaf-bdi run --profile, --model): the shipped ones.
plans:
  protective: {spd: "asaf:protective_spd.plan", pain_matrix: "asaf:protective_pain_matrix.plan"}
  thesis: {spd: "asaf:spd.plan", pain_matrix: "asaf:pain_matrix.plan"}
config:
  default_model: v3.2
  models:
    # App. B, Table B.4 (arm definition, metres); the default model's joint ranges and
    # faulty region are the manifest's joints above.
    v3.2:
      arm: {shoulder_offset_y: 0.098, shoulder_offset_z: 0.100, elbow_offset_y: 0.0,
            upper_arm_length: 0.090, lower_arm_length: 0.05055, hand_offset_x: 0.058,
            hand_offset_z: 0.0159}
    v3.3:
      arm: {shoulder_offset_y: 0.098, shoulder_offset_z: 0.100, elbow_offset_y: 0.015,
            upper_arm_length: 0.105, lower_arm_length: 0.05595, hand_offset_x: 0.05775,
            hand_offset_z: 0.01231}
      limits: {RShoulderPitch: [-2.0857, 2.0857], RShoulderRoll: [-1.3265, 0.3142],
               RElbowYaw: [-2.0857, 2.0857], RElbowRoll: [0.0349, 1.5446],
               RWristYaw: [-1.8238, 1.8238]}
      # V3.3 stops at 1.5446: its region is declared below the stop, 0.01 rad apart as on V3.2.
      faulty_regions:
        RElbowRoll: {side: positive, low: 1.5346, medium: 1.5446, high: 1.6446}
  # Motor torque limits (N m): the V5 URDF (ros-naoqi nao_robot), with its gear ratios
  # (Table B.12 lists the motor types); the speed limits are the manifest's joints above.
  joints:
    RShoulderPitch: {effort: 1.329, axis: [0, 1, 0], gear: 150.27}
    RShoulderRoll: {effort: 1.783, axis: [0, 0, 1], gear: 173.22}
    RElbowYaw: {effort: 1.547, axis: [1, 0, 0], gear: 150.27}
    RElbowRoll: {effort: 1.532, axis: [0, 0, 1], gear: 173.22}
    RWristYaw: {effort: 0.4075, axis: [1, 0, 0], gear: 50.61}
  # NAO's link masses (kg) and inertias (kg m^2, diagonal) from the V5 URDF.
  links:
    torso: {mass: 1.04956, inertia: [3.08e-3, 2.88e-3, 1.59e-3]}
    RShoulder: {mass: 0.09304, inertia: [1.83e-5, 1.39e-5, 2.02e-5]}
    RBicep: {mass: 0.15777, inertia: [1.03e-4, 2.71e-4, 2.55e-4]}
    RElbow: {mass: 0.06483, inertia: [5.60e-6, 2.66e-5, 2.76e-5]}
    RForeArm: {mass: 0.07761, inertia: [2.47e-5, 3.85e-5, 3.59e-5]}
    r_wrist: {mass: 0.18533, inertia: [6.86e-5, 1.36e-4, 1.33e-4]}
  # Reflected motor inertia. A geared joint's rotor is seen at the output times the gear
  # ratio squared (N = 150-173 here), which dwarfs the links' own inertia; with the bare
  # link inertias a 1 N push drives the joints to the velocity cap and through their
  # limits even at full stiffness (measured). The links' inertias are scaled by
  # `inertia_scale` to stand for it.
  inertia_scale: 50
  chains:
    RArm: [RShoulderPitch, RShoulderRoll, RElbowYaw, RElbowRoll, RWristYaw]
  # The collaborative posture: the arm held forward, the elbow half bent, compliant
  # enough at the elbow for a person to move the hand.
  initial_pose: {RShoulderPitch: 0.0, RShoulderRoll: -0.3, RElbowYaw: 0.0, RElbowRoll: 0.7,
                 RWristYaw: 0.0}
  collaborative_stiffness: {RShoulderPitch: 0.8, RShoulderRoll: 0.8, RElbowYaw: 0.8,
                            RElbowRoll: 0.15, RWristYaw: 0.5}
  # The red marker on the hand (the empathy experiment's target, Sec. 5.2.2).
  marker: {radius: 0.018, rgba: [0.9, 0.05, 0.05, 1.0]}
  sensor:
    bits: 12                   # magnetic rotary encoder: a quantum of 2*pi/4096 rad
    noise_std: 0.0             # rad; the safety benchmark turns it on
    # A change within this many noise deviations counts as similar (the similarity
    # epsilon of pattern data acquisition, docs/rules.md, section 2): at rest a noisy
    # sensor then shows no direction, and prediction starts upwards (+1, docs/rules.md §3).
    similarity_sigmas: 5
    range_tolerance: 0.02      # rad past the joint's range a reading may still be true
    # The motor's own measurement (in the simulator, the joint's true net motion over the
    # last 5 readings; on a NAO its current and back-EMF) says the joint moves faster
    # than this: the kernel's "stuck while it moves" check (docs/asaf.md, "Special
    # readings") takes it.
    moving_speed: 0.1          # rad/s
    # ... and by at least this much: a slow joint can show the same noisy, quantised
    # reading 5 times over 3 quanta (measured), never over 0.01 rad (6.5 quanta, 5 noise
    # deviations of the benchmark's sensor)
    moving_rad: 0.01
  physics:
    timestep_s: 0.005
    gravity: -9.81
    # The joint motors' position control: PyBullet's default position gain (0.1) swings
    # the heavy (inertia x50) arm up to 0.9 rad past its posture when it is stiffened;
    # NAO's controller returns without overshoot. 0.02 does too, and changes nothing
    # before that (a push is torque-limited either way).
    position_gain: 0.02
    velocity_gain: 1.0
  # The human pushing the hand (Sec. 4.1.5): the hand of a person moving at `speed`
  # along the push direction, horizontal (elbow roll in the horizontal plane) or
  # vertical (the forearm turned up by RElbowYaw), pulling the robot's hand with a
  # spring-damper whose force never exceeds the peak force. The speeds give elbow
  # speeds of 0.3-1 rad/s, as in the thesis's pushes (Tables 6.4-6.5 and 6.8-6.9). Peak forces are
  # ones a person uses on a NAO's hand: enough to move it at the collaborative stiffness
  # (the elbow yields above 0.15 * 1.532 N m over the 0.11 m forearm, about 2 N) and not
  # always enough to overpower full stiffness (about 13 N at the elbow, 9 N at the
  # shoulder roll). The person lets go when the hand stops giving way.
  human:
    peak_force_n: [3.0, 6.0]
    speed_m_s: [0.03, 0.12]
    ramp_s: [0.2, 0.8]
    onset_s: [0.3, 1.5]
    duration_s: [3.0, 6.0]
    jitter_n: 0.3              # standard deviation of the hand's tremor, N
    directions: [horizontal, vertical]
    vertical_elbow_yaw: -1.5708  # the forearm turned so that elbow roll moves the hand down
    spring_n_m: 200.0          # the person's arm: stiffness (N/m) ...
    damping_n_s_m: 10.0        # ... and damping (N s/m) of the pull on the robot's hand
    resistance_speed: 0.01     # m/s: slower than this while pulling at the peak force,
    resistance_time_s: 0.15    # for this long, and the person lets go
    release_s: 0.2
    # A benign push (--scenario benign-push): the person moves the hand only until the
    # elbow reaches a target angle well inside its safe range (the region starts at
    # 1.5521 rad), slowing down to stop there, holds it and lets go. It tells a mind
    # that protects from one that stops every push (asaf-bdi bench safety).
    benign:
      target_rad: [0.95, 1.30]
      decel_m_s2: 0.4          # how hard the person's hand slows down to stop
      hold_s: 0.5              # how long they hold the hand there
  # Sensor faults that `asaf-bdi run --fault` injects into the elbow's encoder from
  # `at_s` on (robots/nao/faults.py): nan and stuck persist, spike and blip are one reading,
  # dropout loses `dropout_readings` readings, noise adds `noise_rad` of noise.
  faults:
    at_s: 1.5
    # link faults (robots/nao/faults.py, LinkFault): when the link fails, and for how
    # long, unless a run says otherwise; 1.3 s is as a push begins
    link_at_s: 1.3
    link_s: 1.0
    spike_rad: 0.6
    # a blip the joint could have made: within a push's reach over 10 ms plus the
    # 0.05 rad beyond which a reading is special (plans/reflex.plan, impossible_margin)
    blip_rad: 0.045
    dropout_readings: 2
    noise_rad: 0.3
  # The empathy experiment (Sec. 5.2.2, 6.3; Fig. 5.3): an Observer NAO watches the red
  # marker on the Mediator's hand while a person moves the Mediator's arm up or down by
  # its fingertips. The Mediator's arm hangs straight in the plane of shoulder pitch.
  empathy:
    mediator_pose: {RShoulderPitch: 0.0, RShoulderRoll: -0.0087, RElbowYaw: 0.0,
                    RElbowRoll: 0.0087, RWristYaw: 0.0}
    mediator_stiffness: {RShoulderPitch: 0.6, RShoulderRoll: 1.0, RElbowYaw: 1.0,
                         RElbowRoll: 1.0, RWristYaw: 1.0}
    observer_base: [0.0, -0.80, 0.0]   # the Observer stands to the Mediator's right ...
    observer_yaw: 1.5708               # ... facing it
    camera:                            # the Observer's head camera (NAO V4/V5: 60.9 x 47.6 deg)
      eye: [0.0, -0.68, 0.12]
      target: [0.0, -0.098, 0.10]
      width: 320
      height: 240
      vfov_deg: 47.6
      hfov_deg: 60.9
      near: 0.01
      far: 5.0
      period_s: 0.0333                 # 30 frames per second
    calibration_poses: [-1.8, -1.2, -0.6, 0.0, 0.6, 1.2, 1.8]   # RShoulderPitch, rad
    marker_rule: {min_red_share: 0.5, min_red: 25, min_pixels: 20}  # chromaticity r = R/(R+G+B)
    lighting:                          # TinyRenderer light for the three test conditions
      default: {direction: [0.5, -1.0, 1.0], color: [1.0, 1.0, 1.0], ambient: 0.6, diffuse: 0.35, shadow: 0}
      dim: {direction: [0.5, -1.0, 1.0], color: [0.35, 0.35, 0.35], ambient: 0.25, diffuse: 0.2, shadow: 0}
      shadow: {direction: [-1.0, 1.0, 0.6], color: [1.0, 1.0, 1.0], ambient: 0.3, diffuse: 0.6, shadow: 1}
    human:                             # a person holding the Mediator's fingertips
      peak_force_n: [6.0, 10.0]
      speed_m_s: [0.08, 0.25]
      ramp_s: [0.2, 0.6]
      onset_s: [0.3, 1.0]
      duration_s: [4.0, 6.0]
      jitter_n: 0.2
      spring_n_m: 200.0
      damping_n_s_m: 10.0
      resistance_speed: 0.01
      resistance_time_s: 0.15
      release_s: 0.2
      reaction_s: 0.3                  # from hearing "Stop now" to letting go
    approach: {distance_m: 0.2, duration_s: 2.0}   # the Observer's walk towards the scene
    projection_tolerance: 0.05         # rad past the shoulder's range a projection may be true
