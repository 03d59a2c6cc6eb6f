# What the recorded trials need besides their readings (thesis_trials.csv).
# initial_cdv: the consciousness direction value each thesis run started from (Sec. 9 of
# the ASAF rules): online push trials 1-5 (Tables 6.34-6.55), the Pain Matrix elbow
# example (Table 6.62), and the empathy runs (Tables 6.71-6.83). Other trials draw a
# seeded random CDV.
initial_cdv:
  online-push-1: 6
  online-push-2: 126
  online-push-3: 138
  online-push-4: 65
  online-push-5: 105
  pm-push-up: 119
  empathy-spd-up: 2
  empathy-spd-down: 2
  empathy-pm-up: 95
  empathy-pm-down: 119
