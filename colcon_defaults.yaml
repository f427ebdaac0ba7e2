# `colcon build` from a workspace does not look inside this package for placing_interfaces;
# `colcon build --base-paths src/placing src/placing/placing_interfaces` names it, and so does
# this file when colcon is run from the repository root.
build:
  base-paths:
    - .
    - placing_interfaces
