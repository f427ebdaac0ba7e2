# Objects the planner knows by name: the five placed in the thesis (Bianchi 2020, 4.1 and 4.2).
# The object frame is the centre of the bounding box; size is [x, y, z] [m] with x the longer
# base edge and z up when the object stands on its base; mass [kg]; com [m] in the object frame
# (default: the centre). Optional: mesh (a file relative to this one, read with open3d; its
# convex hull is used), scale (mesh units to metres).
#
# Base edges are the thesis's; it gives no heights or masses, so these are assumed from the goods
# named there (say so when quoting them):
#   small_box:     a small carton, 5 cm high, 0.25 kg (assumed).
#   box_26x20:     a carton, 12 cm high, 1.0 kg (assumed).
#   box_26x16:     a carton, 10 cm high, 0.8 kg (assumed).
#   water_bottles: 18 x 24 cm fits 3 x 4 bottles of 6 cm diameter: twelve 0.33 l PET bottles
#                  about 17 cm high, 0.345 kg each (0.33 kg water + bottle) -> 4.1 kg.
#   can_package:   40 x 27 cm fits 6 x 4 standard 330 ml cans (66 mm diameter, 115 mm high,
#                  about 0.35 kg full; the thesis's package holds 24 cans) -> 8.4 kg, 11.5 cm
#                  plus tray and film -> 12 cm.
# The planner refuses an object heavier than the robot's payload less its tool (INVALID_REQUEST):
# the default cell's UR10 carries 10 - 0.8 = 9.2 kg, all of these; the Panda cell's 3 kg is less
# than the bottles and the cans.
objects:
  small_box:
    size: [0.19, 0.08, 0.05]
    mass: 0.25
  box_26x20:
    size: [0.26, 0.205, 0.12]
    mass: 1.0
  box_26x16:
    size: [0.26, 0.16, 0.10]
    mass: 0.8
  water_bottles:
    size: [0.24, 0.18, 0.17]
    mass: 4.1
  can_package:
    size: [0.40, 0.27, 0.12]
    mass: 8.4
