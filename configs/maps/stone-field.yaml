# Stone field: hand-made model of the thesis's first test ("Prueba 1"), stones on a flat seabed.
#
# The Sparus II flies at 4 m altitude from (5, 30) towards the goal at (110, 30), 105 m away, across
# 18 stones 1.4-5.5 m across, of various heights. Stones lower than the keel (altitude - hull
# radius = 3.885 m; heights 1.5-3.0 m here) are seen by the sonar but passed over; the others must be
# avoided. Several tall stones sit on the straight start-goal line, and a C-shaped rock at x = 93-97
# opens towards the start with a 2 m wide bay on the line: driving straight runs into a dead end.
name: stone-field
description: "Thesis test 1: an irregular field of stones, some low enough to pass over."
size: [120.0, 60.0]
altitude: 4.0
start: {x: 5.0, y: 30.0, heading: 0.0}
goal: {x: 110.0, y: 30.0, radius: 2.0}
obstacles:
  - {shape: circle, x: 17.0, y: 27.0, radius: 0.7, height: 2.2}
  - {shape: circle, x: 22.0, y: 33.0, radius: 1.5, height: 6.0}
  - {shape: polygon, points: [[28.5, 27.8], [31.2, 28.1], [32.0, 30.2], [30.4, 31.6], [28.2, 30.9]], height: 7.5}
  - {shape: circle, x: 35.0, y: 40.0, radius: 0.8, height: 4.2}
  - {shape: polygon, points: [[36.8, 25.0], [39.5, 25.4], [39.0, 27.3], [37.2, 27.0]], height: 2.0}
  - {shape: circle, x: 44.0, y: 35.0, radius: 2.2, height: 8.0}
  - {shape: polygon, points: [[47.5, 26.0], [52.5, 26.5], [53.0, 29.5], [51.0, 29.0], [50.5, 27.8], [48.0, 28.2]], height: 5.5}
  - {shape: circle, x: 56.0, y: 31.0, radius: 1.0, height: 1.5}
  - {shape: polygon, points: [[60.5, 29.0], [63.5, 28.6], [64.5, 31.5], [62.8, 33.5], [60.2, 32.4]], height: 9.0}
  - {shape: circle, x: 63.0, y: 22.0, radius: 1.8, height: 4.5}
  - {shape: polygon, points: [[68.5, 28.5], [71.8, 28.2], [72.0, 30.6], [69.0, 31.0]], height: 3.0}
  - {shape: circle, x: 76.0, y: 36.0, radius: 1.2, height: 6.5}
  - {shape: polygon, points: [[78.0, 26.2], [81.5, 26.0], [82.5, 28.8], [80.5, 30.4], [78.4, 29.6]], height: 7.0}
  - {shape: circle, x: 86.0, y: 24.0, radius: 2.5, height: 10.0}
  - {shape: polygon, points: [[86.8, 32.0], [89.6, 32.4], [89.0, 34.6], [87.0, 34.2]], height: 2.5}
  - {shape: polygon, points: [[97.0, 28.0], [97.0, 32.0], [93.0, 32.0], [93.0, 31.0], [95.5, 31.0], [95.5, 29.0], [93.0, 29.0], [93.0, 28.0]], height: 6.0}
  - {shape: circle, x: 100.0, y: 22.0, radius: 1.4, height: 5.0}
  - {shape: circle, x: 101.0, y: 37.0, radius: 1.0, height: 3.0}
