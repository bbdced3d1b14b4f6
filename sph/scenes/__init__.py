"""Scenes: what a case file's ``scene`` key names."""
from .channel import Channel
from .droplet import Droplet
from .hydrostatic import Hydrostatic
from .poiseuille import Poiseuille

SCENES = {cls.name: cls for cls in (Droplet, Poiseuille, Hydrostatic, Channel)}
