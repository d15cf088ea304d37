"""slom_mj: the springy-legged offset-mass hopper in MuJoCo and as an exact rigid-body model."""
__version__ = "0.1.0"
