# What the recorded trials need besides their readings (thesis_trials.csv).
# initial_cdv: the consciousness direction value each thesis run started from
# (docs/rules.md, section 9): online push trials 1-5 (Tables 6.34-6.55), the Pain Matrix
# shoulder example (Table 6.62), and the empathy runs (Tables 6.71-6.83). Other trials draw
# a seeded random CDV.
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

# booster: the Pain Matrix's Booster the thesis printed with each Pain Matrix trial. It
# differs per trial and the thesis does not say how it was set (docs/rules.md, section 8).
# A replay with the thesis's plans uses it; --booster or --plan replace it.
booster:
  pm-push-up: 0.000856642   # Tables 6.63-6.64: 1.4772 + 0.000856642 = 1.4780566
  pm-rest: 0.001029         # Table C.22
  empathy-pm-up: 0.000343   # Table 6.78: its totals add 0.000343 (the text also prints 0.000787)
  empathy-pm-down: 0.000343
