# The thesis's numbered tables and sections (Anshar, UTS 2017), for checking every
# "Table N.M" and "Sec. N.M" the project cites (tests/test_docs.py).
#
# tables: a chapter's (or appendix's) tables are numbered from 1 up; the number here is
#   its last table: the highest that its text, its captions, the trials' sources
#   (data/thesis_trials.csv) or the rules (docs/rules.md, checked against its tables)
#   name. Chapters 1, 2 and 7 have none that any of them names.
# sections: the sections its headings number, the section its Chapter 3 names in
#   Chapter 2 (2.2.3), and 6.3.2, the Pain Matrix part of Sec. 6.3 (after 6.3.1, its SPD
#   part) that the rules quote.
tables:
  "3": 3
  "4": 1
  "5": 3
  "6": 83
  "B": 17
  "C": 22
sections: [
  "1.1", "1.2", "1.3", "1.4", "1.5", "1.6", "1.7",
  "2.2.3",
  "3.1", "3.1.1", "3.2", "3.2.1", "3.2.2", "3.2.3", "3.3", "3.4", "3.4.1", "3.4.2", "3.5",
  "3.5.1",
  "4.1", "4.1.1", "4.1.2", "4.1.3", "4.1.4", "4.1.5", "4.2", "4.2.1", "4.2.2",
  "5.1", "5.2", "5.2.1", "5.2.2", "5.3",
  "6.1", "6.2", "6.2.1", "6.2.2", "6.3", "6.3.1", "6.3.2",
  "7.1", "7.1.1", "7.1.2", "7.1.3", "7.1.4", "7.2", "7.2.1", "7.2.2",
]
