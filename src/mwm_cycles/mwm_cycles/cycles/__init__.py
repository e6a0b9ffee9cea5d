"""Plain-Python working-cycle core of mwm_cycles (no ROS import).

Modules: :mod:`.scenario` (YAML format and loader), :mod:`.operator` (human operator model and
scenario driver, shared by the offline runner and the live driver node), :mod:`.runner` (offline
closed loop), :mod:`.metrics` (summary), :mod:`.plots` (figures), :mod:`.thesis` (Tables 6.1 and
6.2), :mod:`.study` (sweeps and optimisation), :mod:`.cli` (``mwm-sim``).
"""
