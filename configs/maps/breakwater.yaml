# Breakwater: hand-made model of the thesis's second test ("Prueba 2"), aligned columns across the route.
#
# The Sparus II flies at 4 m altitude from (5, 30) towards the goal at (110, 30). A row of 15
# columns of 1.2 m diameter and 10 m height crosses the whole map at x = 60, one every 3.9 m
# (gaps of 2.7 m), with a column right on the straight start-goal line. A shorter second row of 6
# columns at x = 75, offset by half a spacing, closes the lanes behind the central gaps, so the
# vehicle has to weave through both rows.
name: breakwater
description: "Thesis test 2: a breakwater of aligned columns with 2.7 m gaps, plus a shorter staggered row."
size: [120.0, 60.0]
altitude: 4.0
start: {x: 5.0, y: 30.0, heading: 0.0}
goal: {x: 110.0, y: 30.0, radius: 2.0}
obstacles:
  - {shape: circle, x: 60.0, y: 2.7, radius: 0.6, height: 10.0}
  - {shape: circle, x: 60.0, y: 6.6, radius: 0.6, height: 10.0}
  - {shape: circle, x: 60.0, y: 10.5, radius: 0.6, height: 10.0}
  - {shape: circle, x: 60.0, y: 14.4, radius: 0.6, height: 10.0}
  - {shape: circle, x: 60.0, y: 18.3, radius: 0.6, height: 10.0}
  - {shape: circle, x: 60.0, y: 22.2, radius: 0.6, height: 10.0}
  - {shape: circle, x: 60.0, y: 26.1, radius: 0.6, height: 10.0}
  - {shape: circle, x: 60.0, y: 30.0, radius: 0.6, height: 10.0}
  - {shape: circle, x: 60.0, y: 33.9, radius: 0.6, height: 10.0}
  - {shape: circle, x: 60.0, y: 37.8, radius: 0.6, height: 10.0}
  - {shape: circle, x: 60.0, y: 41.7, radius: 0.6, height: 10.0}
  - {shape: circle, x: 60.0, y: 45.6, radius: 0.6, height: 10.0}
  - {shape: circle, x: 60.0, y: 49.5, radius: 0.6, height: 10.0}
  - {shape: circle, x: 60.0, y: 53.4, radius: 0.6, height: 10.0}
  - {shape: circle, x: 60.0, y: 57.3, radius: 0.6, height: 10.0}
  - {shape: circle, x: 75.0, y: 20.25, radius: 0.6, height: 10.0}
  - {shape: circle, x: 75.0, y: 24.15, radius: 0.6, height: 10.0}
  - {shape: circle, x: 75.0, y: 28.05, radius: 0.6, height: 10.0}
  - {shape: circle, x: 75.0, y: 31.95, radius: 0.6, height: 10.0}
  - {shape: circle, x: 75.0, y: 35.85, radius: 0.6, height: 10.0}
  - {shape: circle, x: 75.0, y: 39.75, radius: 0.6, height: 10.0}
