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
