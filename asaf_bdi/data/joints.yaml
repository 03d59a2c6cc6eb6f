# What each joint sensor can report, for telling a true reading from a special one
# (docs/rules.md, section 7). Ranges: NAO V3.2, Table B.8 (right arm), in radians.
#
# tolerance: how far beyond the mechanical range a reading still counts as a reading.
#   The thesis's own elbow data reaches 1.61526 rad in magnitude (Table 6.59), 0.053 rad
#   past the V3.2 limit, so the tolerance is 0.1 rad.
# max_speed: faster than this between two readings is not a joint moving (rad/s). The
#   NAO arm motors' no-load speed is near 8 rad/s; this project takes 8.
# The thesis records its Pain Matrix elbow trials with negative angles (Tables 6.59,
#   C.22: the mirrored convention of LElbowRoll, Table B.7), so the replays accept the
#   elbow's range on both signs.
tolerance: 0.1
joints:
  RShoulderPitch: {range: [-2.0857, 2.0857], max_speed: 8.0}
  RShoulderRoll: {range: [-1.6494, -0.0087], max_speed: 8.0}
  RElbowYaw: {range: [-2.0857, 2.0857], max_speed: 8.0}
  RElbowRoll: {range: [-1.5621, 1.5621], max_speed: 8.0}
  RWristYaw: {range: [-1.8238, 1.8238], max_speed: 8.0}
