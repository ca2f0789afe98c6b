"""The simulated world and sensors, each a component of arrays over a batch of envs: the seabed and
its obstacles (``world``, ray casting in ``raycast``), the Sparus II's dynamics (``vehicle``), the
current (``current``), dead reckoning (``navigation``), the MSIS (``sonar``), the obstacle detector
(``detector``) and the memory of detections (``memory``).

Nothing here knows of planning, observations, policies or training: this layer imports only the
maps and the config.
"""
