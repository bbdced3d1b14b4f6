"""What the sph pipelines and the tests share: channel points and how to score them, the
channel's drive budget, the timed SPH step and the peer it is timed beside, the droplets of
the surface-tension checks."""
