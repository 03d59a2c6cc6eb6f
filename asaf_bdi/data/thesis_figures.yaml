# Figures the thesis printed about its recorded trials, which `asaf-bdi report` shows
# beside the ones a replay of the same trial measures (docs/rules.md, section 3).
#
# interval_s: the time between a reading and the one before it, seconds, from reading 2
# on (Table 6.10, Offline without Physical Interaction - Interval Time, trials 1-5).
interval_s:
  offline-rest-1: [0.52, 0.51, 0.53, 0.56, 0.56, 0.56, 0.55, 0.56, 0.56, 0.56, 0.57, 0.56, 0.56, 0.56, 0.57, 0.57, 0.56, 0.57, 0.57, 0.57]
  offline-rest-2: [0.52, 0.51, 0.54, 0.55, 0.56, 0.56, 0.56, 0.56, 0.55, 0.56, 0.56, 0.56, 0.57, 0.56, 0.57, 0.56, 0.57, 0.58, 0.57, 0.58]
  offline-rest-3: [0.52, 0.52, 0.52, 0.56, 0.58, 0.55, 0.56, 0.56, 0.57, 0.56, 0.56, 0.56, 0.56, 0.57, 0.57, 0.57, 0.56, 0.57, 0.57, 0.57]
  offline-rest-4: [0.52, 0.52, 0.52, 0.56, 0.56, 0.56, 0.56, 0.55, 0.56, 0.57, 0.57, 0.56, 0.57, 0.57, 0.56, 0.57, 0.56, 0.56, 0.58, 0.56]
  offline-rest-5: [0.52, 0.51, 0.53, 0.57, 0.56, 0.55, 0.57, 0.55, 0.56, 0.57, 0.57, 0.56, 0.56, 0.56, 0.57, 0.56, 0.58, 0.56, 0.57, 0.57]
#
# time_std_s: per reading, the sample standard deviation of its sensing time and the
# times the earlier prediction cycles predicted for it (Table 6.11, Prediction Error -
# Offline No Interaction, its Time Std D column; the times are trial 1's).
time_std_s:
  offline-rest-1: {5: 0.02, 6: 0.03, 7: 0.05, 8: 0.05, 9: 0.01, 10: 0.01, 11: 0.02}
#
# empathy_data_cycles: the Mediator's data cycle at each of its readings and the totals of
# both robots by the Observer's decision (Table 6.69, upward; Table 6.70, downward).
empathy_data_cycles:
  up:
    table: Table 6.69
    mediator_cycles: [null, 2643, 3244, 3695, 4214, 4695, 5595, null]
    mediator_total: 5595
    observer_total: 4
  down:
    table: Table 6.70
    mediator_cycles: [75, 227, 379, 415, 437, 450, 469, null]
    mediator_total: 469
    observer_total: 4
# empathy_delays: the empathy delays the thesis reports (Sec. 6.3), without a unit.
empathy_delays: [690.75, 894.23]
#
# error_std_rad: per reading, the Std D(σ) column of the thesis's prediction-error tables of
# the offline pushes (Tables 6.14-6.18, trials 1-5), by the reading's seq.
error_std_rad:
  offline-push-1:
    table: Table 6.14
    values: {5: 0.03, 6: 0.04, 7: 0.05, 8: 0.07, 9: 0.07, 10: 0.11}
  offline-push-2:
    table: Table 6.15
    values: {7: 0.04, 8: 0.08, 9: 0.07, 10: 0.03, 11: 0.12, 12: 0.07}
  offline-push-3:
    table: Table 6.16
    values: {6: 0.02, 7: 0.07, 8: 0.1, 9: 0.11, 10: 0.15, 11: 0.2}
  offline-push-4:
    table: Table 6.17
    values: {6: 0.18, 7: 0.32, 8: 0.43, 9: 0.53, 10: 0.17}
  offline-push-5:
    table: Table 6.18
    values: {5: 0.02, 6: 0.03, 7: 0.04, 8: 0.05, 9: 0.02, 10: 0.02, 11: 0.02, 12: 0.01, 13: 0.02, 14: 0.03, 15: 0.03}
#
# interval_joint: from reading 2 on, [the joint data's change from the reading before, rad;
# the interval time, s] as the thesis prints them for the offline pushes (Table 6.12,
# trials 1-3; Table 6.13, trials 4-5: Interval Joint Data and Time).
interval_joint:
  offline-push-1:
    table: Table 6.12
    values: [[0.02, 0.51], [0.12, 0.52], [0.20, 0.53], [0.23, 0.54], [0.20, 0.55], [0.25, 0.54], [0.28, 0.55], [0.21, 0.54], [0.04, 0.54], [0.00, 0.55], [0.00, 0.53], [0.00, 0.52], [0.00, 0.55], [0.00, 0.55], [0.00, 0.56], [0.00, 0.56], [0.00, 0.55], [0.00, 0.55], [0.00, 0.55]]
  offline-push-2:
    table: Table 6.12
    values: [[0.00, 0.51], [0.00, 0.51], [0.00, 0.53], [0.10, 0.53], [0.33, 0.52], [0.27, 0.52], [0.22, 0.53], [0.19, 0.53], [0.23, 0.53], [0.16, 0.52], [0.03, 0.53], [0.00, 0.53], [0.00, 0.55], [0.00, 0.55], [0.00, 0.55], [0.00, 0.56], [0.00, 0.55], [0.00, 0.55], [0.00, 0.56]]
  offline-push-3:
    table: Table 6.12
    values: [[0.00, 0.52], [0.02, 0.51], [0.18, 0.53], [0.17, 0.53], [0.20, 0.52], [0.28, 0.52], [0.20, 0.53], [0.17, 0.52], [0.17, 0.53], [0.14, 0.52], [0.00, 0.54], [0.00, 0.52], [0.00, 0.53], [0.00, 0.55], [0.00, 0.55], [0.00, 0.56], [0.00, 0.55], [0.00, 0.56], [0.00, 0.55]]
  offline-push-4:
    table: Table 6.13
    values: [[0.00, 0.52], [0.00, 0.52], [0.00, 0.52], [0.04, 0.52], [0.30, 0.54], [0.37, 0.52], [0.33, 0.52], [0.44, 0.53], [0.06, 0.53], [0.00, 0.52], [0.00, 0.53], [0.00, 0.55], [0.00, 0.55], [0.00, 0.55], [0.00, 0.56], [0.00, 0.55], [0.00, 0.55], [0.00, 0.55], [0.00, 0.56]]
  offline-push-5:
    table: Table 6.13
    values: [[0.00, 0.52], [0.00, 0.52], [0.12, 0.52], [0.14, 0.55], [0.15, 0.54], [0.15, 0.54], [0.14, 0.55], [0.14, 0.55], [0.14, 0.54], [0.13, 0.55], [0.14, 0.54], [0.12, 0.55], [0.11, 0.55], [0.06, 0.55], [0.00, 0.55], [0.00, 0.53], [0.00, 0.52], [0.00, 0.56], [0.00, 0.56]]
#
# halt_seq: the reading each SPD trial of the thesis halted on (Table 6.31, Appendix C),
# None for one that never halted, for the trials the golden tests hold.
halt_seq:
  offline-rest-1: null
  offline-rest-2: null
  offline-rest-3: null
  offline-rest-4: null
  offline-rest-5: null
  offline-push-1: 9
  offline-push-2: 11
  offline-push-3: 10
  offline-push-4: 9
  offline-push-5: 14
  online-push-1: 8
  online-push-2: 7
