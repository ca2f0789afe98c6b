# The thesis's simulation as closely as this env allows: intensity from the incidence angle (the mean
# of sin(grazing) per bin, its chapter 4.2), the peak-and-shadow detector, no current, exact navigation.
sonar:
  intensity_model: thesis
detector:
  type: thesis
current:
  speed: 0.0
  speed_sigma: 0.0
  direction_sigma: 0.0
navigation:
  drift: 0.0
  velocity_noise: 0.0
