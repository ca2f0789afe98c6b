# The polar sonar image (head positions x range bins, uint8) plus the navigation vector, for
# MultiInputPolicy.
obs_mode: image
