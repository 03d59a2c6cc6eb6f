# What each joint sensor can report, for telling a true reading from a special one
# (docs/rules.md, section 7). Ranges: NAO V3.2, Table B.8 (right arm), in radians.
#
# tolerance: how far beyond the mechanical range a reading still counts as a reading.
#   The Observer's projections of the Mediator's shoulder reach -2.1 rad (Table 6.75),
#   0.014 rad past its range, and an encoder reads a little past a nominal limit; the
#   tolerance is 0.1 rad.
# max_speed: faster than this between two readings is not a joint moving (rad/s). The
#   NAO arm motors' no-load speed is near 8 rad/s; this project takes 8.
tolerance: 0.1
joints:
  RShoulderPitch: {range: [-2.0857, 2.0857], max_speed: 8.0}
  RShoulderRoll: {range: [-1.6494, -0.0087], max_speed: 8.0}
  RElbowYaw: {range: [-2.0857, 2.0857], max_speed: 8.0}
  RElbowRoll: {range: [0.0087, 1.5621], max_speed: 8.0}
  RWristYaw: {range: [-1.8238, 1.8238], max_speed: 8.0}
