"""The ASAF reasoning kernels (../docs/asaf.md): pure functions and small state machines,
one module per concept of the thesis. ``mind.RobotMind`` connects them to a BDI agent."""
