"""The ``asaf-bdi`` commands, one module each: ``add(sub)`` adds the command's parser to
the CLI's subparsers, and the parser's ``func`` runs it.

``SUMMARIES`` gives each command's line in ``asaf-bdi --help``, in the order it lists
them, so that the list needs none of the command modules imported."""

SUMMARIES = {
    "check": "check .plan files and report every problem",
    "fmt": "rewrite .plan files in canonical form",
    "run": "run the Robot Mind on the simulated NAO arm (or a plan on a sensor)",
    "bench": "benchmarks: bench safety, bench empathy, bench faults, bench naoqi",
    "sweep": "a grid of episodes on processes or Ray, resumable",
    "calibrate": "let the robot find its own faulty regions (run --thresholds self)",
    "trials": "list the recorded trials of the thesis",
    "replay": "feed a recorded trial or a CSV into the Robot Mind",
    "report": "write a run's tables (Markdown, HTML) and plots (PNG)",
    "runs": "list the stored runs (newest first), or delete some",
    "actions": "list the actions, percepts and pain events plugins register, and each "
               "robot's joints",
    "new": "write a new pain response to start from: NAME.plan and NAME_properties.py",
    "test": "property tests of a plan: its own properties and the defaults",
    "lsp": "the language server for .plan files (stdio), for editors",
}
