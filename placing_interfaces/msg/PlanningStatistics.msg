# How a place request was answered. Times are wall-clock seconds; -1 where it never happened.

# From the start of the search to its first feasible placement [s].
float64 time_to_first_feasible
# From the start of the search to the best placement returned [s].
float64 time_to_best
# Placement search [s].
float64 search_time
# Arm motion planning and time parameterisation [s].
float64 motion_time
# The whole service call [s].
float64 total_time

# Monte Carlo rollouts, and the checks they ran.
uint64 rollouts
uint64 collision_checks
uint64 support_checks
uint64 ik_calls
# Feasible placements seen during the search.
uint64 feasible_placements
